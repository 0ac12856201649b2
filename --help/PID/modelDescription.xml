<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="PID" guid="{83da99e0-6b49-a94b-29b4-9ab5907a9cc7}" description="Saturated PID controller of one robot joint" author="jointdf" version="0.1.0" generationTool="jointdf fmi2-export 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="PID" needsExecutionTool="false" completedIntegratorStepNotNeeded="true" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
  <CoSimulation modelIdentifier="PID" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
  <UnitDefinitions>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="N.m/(rad.s)">
      <BaseUnit kg="1" m="2" s="-3" rad="-1"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="rad.s">
      <BaseUnit s="1" rad="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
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
    <ScalarVariable name="q" valueReference="2" description="Measured link position" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="dq" valueReference="3" description="Measured link velocity" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="tau" valueReference="4" description="Joint torque sat(Kp e + Ki int(e) + Kd e&apos;, tau_max)" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="Kp" valueReference="5" description="Proportional gain" causality="parameter" variability="tunable">
      <Real start="50" unit="N.m/rad"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="Ki" valueReference="6" description="Integral gain" causality="parameter" variability="tunable">
      <Real start="10" unit="N.m/(rad.s)"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="Kd" valueReference="7" description="Derivative gain" causality="parameter" variability="tunable">
      <Real start="20" unit="N.m.s/rad"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="tau_max" valueReference="8" description="Torque saturation level" causality="parameter" variability="tunable">
      <Real start="10" unit="N.m" min="0"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="integral" valueReference="9" description="Integral of the error e; the continuous state in Model Exchange (0 at the start)" causality="local" variability="continuous">
      <Real unit="rad.s"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="der(integral)" valueReference="10" description="Derivative of the integral: e = q_ref - q" causality="local" variability="continuous">
      <Real derivative="10" unit="rad"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies="1 2 3 4 10"/>
    </Outputs>
    <Derivatives>
      <Unknown index="11" dependencies="1 3"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="5" dependencies="1 2 3 4 6 7 8 9"/>
      <Unknown index="10" dependencies="6 7 8 9"/>
      <Unknown index="11" dependencies="1 3 6 7 8 9"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
