<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="PID" instantiationToken="{43481a6d-3071-5d5d-3b18-a343c9f65436}" description="Saturated PID controller of one robot joint" author="jointdf" version="0.1.0" generationTool="jointdf fmi3-export 0.1.0" variableNamingConvention="flat">
  <ModelExchange modelIdentifier="PID" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" providesPerElementDependencies="false" needsCompletedIntegratorStep="false" providesEvaluateDiscreteStates="false"/>
  <CoSimulation modelIdentifier="PID" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" hasEventMode="false" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false"/>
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
    <Float64 name="time" valueReference="11" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="q_ref" valueReference="0" description="Reference joint position" causality="input" variability="continuous" unit="rad" start="0"/>
    <Float64 name="dq_ref" valueReference="1" description="Reference joint velocity" causality="input" variability="continuous" unit="rad/s" start="0"/>
    <Float64 name="q" valueReference="2" description="Measured link position" causality="input" variability="continuous" unit="rad" start="0"/>
    <Float64 name="dq" valueReference="3" description="Measured link velocity" causality="input" variability="continuous" unit="rad/s" start="0"/>
    <Float64 name="tau" valueReference="4" description="Joint torque sat(Kp e + Ki int(e) + Kd e&apos;, tau_max)" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="Kp" valueReference="5" description="Proportional gain" causality="parameter" variability="tunable" unit="N.m/rad" start="50"/>
    <Float64 name="Ki" valueReference="6" description="Integral gain" causality="parameter" variability="tunable" unit="N.m/(rad.s)" start="10"/>
    <Float64 name="Kd" valueReference="7" description="Derivative gain" causality="parameter" variability="tunable" unit="N.m.s/rad" start="20"/>
    <Float64 name="tau_max" valueReference="8" description="Torque saturation level" causality="parameter" variability="tunable" unit="N.m" min="0" start="10"/>
    <Float64 name="integral" valueReference="9" description="Integral of the error e; the continuous state in Model Exchange (0 at the start)" causality="local" variability="continuous" unit="rad.s"/>
    <Float64 name="der(integral)" valueReference="10" description="Derivative of the integral: e = q_ref - q" causality="local" variability="continuous" unit="rad" derivative="9"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="4" dependencies="0 1 2 3 9"/>
    <ContinuousStateDerivative valueReference="10" dependencies="0 2"/>
    <InitialUnknown valueReference="4" dependencies="0 1 2 3 5 6 7 8"/>
    <InitialUnknown valueReference="9" dependencies="5 6 7 8"/>
    <InitialUnknown valueReference="10" dependencies="0 2 5 6 7 8"/>
  </ModelStructure>
</fmiModelDescription>
