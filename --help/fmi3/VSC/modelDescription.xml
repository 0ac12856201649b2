<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="VSC" instantiationToken="{1741c4fa-b177-415b-8fde-781b0477bd2d}" description="Variable structure controller of one robot joint, first- or second-order sliding surface (Machado 1995)" author="jointdf" version="0.1.0" generationTool="jointdf fmi3-export 0.1.0" variableNamingConvention="flat">
  <ModelExchange modelIdentifier="VSC" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" providesPerElementDependencies="false" needsCompletedIntegratorStep="false" providesEvaluateDiscreteStates="false"/>
  <CoSimulation modelIdentifier="VSC" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" hasEventMode="false" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false"/>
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
    <Unit name="s">
      <BaseUnit s="1"/>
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
  <!-- value references: the variable table&apos;s positions, as in FMI 2.0 -->
  <ModelVariables>
    <Float64 name="time" valueReference="14" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="q_ref" valueReference="0" description="Reference joint position" causality="input" variability="continuous" unit="rad" start="0"/>
    <Float64 name="dq_ref" valueReference="1" description="Reference joint velocity" causality="input" variability="continuous" unit="rad/s" start="0"/>
    <Float64 name="ddq_ref" valueReference="2" description="Reference joint acceleration (used by the second-order surface)" causality="input" variability="continuous" unit="rad/s2" start="0"/>
    <Float64 name="q" valueReference="3" description="Measured link position" causality="input" variability="continuous" unit="rad" start="0"/>
    <Float64 name="dq" valueReference="4" description="Measured link velocity" causality="input" variability="continuous" unit="rad/s" start="0"/>
    <Float64 name="ddq" valueReference="5" description="Measured link acceleration (used by the second-order surface)" causality="input" variability="continuous" unit="rad/s2" start="0"/>
    <Float64 name="tau" valueReference="6" description="Joint torque sat(K sigma, tau_max)" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="sigma" valueReference="7" description="Sliding surface: e&apos; + c e (order 1, rad/s) or e&apos;&apos; + 2 xi omega_n e&apos; + omega_n^2 e (order 2, rad/s2)" causality="output" variability="continuous" unit="rad/s^order"/>
    <Int32 name="order" valueReference="8" description="Order of the sliding surface: 1 first-order (FOM), 2 second-order (SOM)" causality="parameter" variability="fixed" min="1" max="2" start="1"/>
    <Float64 name="K" valueReference="9" description="Gain on the sliding surface" causality="parameter" variability="tunable" unit="N.m/(rad/s^order)" min="0" start="10"/>
    <Float64 name="tau_max" valueReference="10" description="Torque saturation level" causality="parameter" variability="tunable" unit="N.m" min="0" start="10"/>
    <Float64 name="c" valueReference="11" description="Eigenvalue of the first-order surface" causality="parameter" variability="tunable" unit="1/s" start="2.5"/>
    <Float64 name="xi" valueReference="12" description="Damping ratio of the second-order surface" causality="parameter" variability="tunable" unit="1" start="2.5"/>
    <Float64 name="omega_n" valueReference="13" description="Natural frequency of the second-order surface" causality="parameter" variability="tunable" unit="rad/s" start="10"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="6" dependencies="0 1 2 3 4 5"/>
    <Output valueReference="7" dependencies="0 1 2 3 4 5"/>
    <InitialUnknown valueReference="6" dependencies="0 1 2 3 4 5 8 9 10 11 12 13"/>
    <InitialUnknown valueReference="7" dependencies="0 1 2 3 4 5 8 9 10 11 12 13"/>
  </ModelStructure>
</fmiModelDescription>
