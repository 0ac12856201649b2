<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="VSC" guid="{bc8b5f2e-7051-a831-d113-131e8b525210}" description="Variable structure controller of one robot joint, first- or second-order sliding surface (Machado 1995)" author="jointdf" version="0.1.0" generationTool="jointdf fmi2-export 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="VSC" needsExecutionTool="false" completedIntegratorStepNotNeeded="true" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
  <CoSimulation modelIdentifier="VSC" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m/(rad/s^order)"/>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
    </Unit>
    <Unit name="rad/s^order"/>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Errors: calls that fail and why (always logged)"/>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusDiscard" description="Steps that could not be completed (always logged)"/>
    <Category name="logEvents" description="Model events: impacts, stick/slip, mode switches"/>
    <Category name="logCalls" description="Every FMI call with its arguments"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="q_ref" valueReference="0" description="Reference joint position" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="dq_ref" valueReference="1" description="Reference joint velocity" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="ddq_ref" valueReference="2" description="Reference joint acceleration (used by the second-order surface)" causality="input" variability="continuous">
      <Real start="0" unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="q" valueReference="3" description="Measured link position" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="dq" valueReference="4" description="Measured link velocity" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="ddq" valueReference="5" description="Measured link acceleration (used by the second-order surface)" causality="input" variability="continuous">
      <Real start="0" unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="tau" valueReference="6" description="Joint torque sat(K sigma, tau_max)" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="sigma" valueReference="7" description="Sliding surface: e&apos; + c e (order 1, rad/s) or e&apos;&apos; + 2 xi omega_n e&apos; + omega_n^2 e (order 2, rad/s2)" causality="output" variability="continuous">
      <Real unit="rad/s^order"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="order" valueReference="8" description="Order of the sliding surface: 1 first-order (FOM), 2 second-order (SOM)" causality="parameter" variability="fixed">
      <Integer start="1" min="1" max="2"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="K" valueReference="9" description="Gain on the sliding surface" causality="parameter" variability="tunable">
      <Real start="10" unit="N.m/(rad/s^order)" min="0"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="tau_max" valueReference="10" description="Torque saturation level" causality="parameter" variability="tunable">
      <Real start="10" unit="N.m" min="0"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="c" valueReference="11" description="Eigenvalue of the first-order surface" causality="parameter" variability="tunable">
      <Real start="2.5" unit="1/s"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="xi" valueReference="12" description="Damping ratio of the second-order surface" causality="parameter" variability="tunable">
      <Real start="2.5" unit="1"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="omega_n" valueReference="13" description="Natural frequency of the second-order surface" causality="parameter" variability="tunable">
      <Real start="10" unit="rad/s"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="7" dependencies="1 2 3 4 5 6"/>
      <Unknown index="8" dependencies="1 2 3 4 5 6"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="7" dependencies="1 2 3 4 5 6 9 10 11 12 13 14"/>
      <Unknown index="8" dependencies="1 2 3 4 5 6 9 10 11 12 13 14"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
