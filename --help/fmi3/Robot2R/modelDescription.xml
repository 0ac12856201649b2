<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Robot2R" instantiationToken="{fe68ded4-0db9-b3d1-d70d-c4096bed98f0}" description="Planar 2R robot arm with friction, dynamic backlash with impacts, or flexibility at each joint" author="jointdf" version="0.1.0" generationTool="jointdf fmi3-export 0.1.0" variableNamingConvention="flat">
  <ModelExchange modelIdentifier="Robot2R" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" providesPerElementDependencies="false" needsCompletedIntegratorStep="false" providesEvaluateDiscreteStates="false"/>
  <CoSimulation modelIdentifier="Robot2R" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" hasEventMode="false" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="J">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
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
    <Float64 name="time" valueReference="55" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="tau1" valueReference="0" description="Motor torque of joint 1" causality="input" variability="continuous" unit="N.m" start="0"/>
    <Float64 name="tau2" valueReference="1" description="Motor torque of joint 2" causality="input" variability="continuous" unit="N.m" start="0"/>
    <Float64 name="q1" valueReference="2" description="Link angle of joint 1" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="q2" valueReference="3" description="Link angle of joint 2" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="dq1" valueReference="4" description="Link velocity of joint 1" causality="output" variability="continuous" unit="rad/s" derivative="2"/>
    <Float64 name="dq2" valueReference="5" description="Link velocity of joint 2" causality="output" variability="continuous" unit="rad/s" derivative="3"/>
    <Float64 name="ddq1" valueReference="6" description="Link acceleration of joint 1 (depends directly on the torques)" causality="output" variability="continuous" unit="rad/s2" derivative="4"/>
    <Float64 name="ddq2" valueReference="7" description="Link acceleration of joint 2 (depends directly on the torques)" causality="output" variability="continuous" unit="rad/s2" derivative="5"/>
    <Float64 name="qm1" valueReference="8" description="Motor angle of joint 1 (the link angle for rigid and friction joints, +-h1/2 from it in backlash contact)" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="qm2" valueReference="9" description="Motor angle of joint 2 (the link angle for rigid and friction joints, +-h2/2 from it in backlash contact)" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="dqm1" valueReference="10" description="Motor velocity of joint 1 (the link velocity for rigid and friction joints and in backlash contact)" causality="output" variability="continuous" unit="rad/s"/>
    <Float64 name="dqm2" valueReference="11" description="Motor velocity of joint 2 (the link velocity for rigid and friction joints and in backlash contact)" causality="output" variability="continuous" unit="rad/s"/>
    <Float64 name="energy" valueReference="12" description="Kinetic + spring + gravity potential energy" causality="output" variability="continuous" unit="J"/>
    <Int32 name="impacts1" valueReference="13" description="Backlash impacts of joint 1 so far" causality="output" variability="discrete"/>
    <Int32 name="impacts2" valueReference="14" description="Backlash impacts of joint 2 so far" causality="output" variability="discrete"/>
    <Float64 name="m1" valueReference="15" description="Tip mass of link 1" causality="parameter" variability="fixed" unit="kg" min="0" start="0.5"/>
    <Float64 name="m2" valueReference="16" description="Tip mass of link 2" causality="parameter" variability="fixed" unit="kg" min="0" start="6.25"/>
    <Float64 name="r1" valueReference="17" description="Length of link 1" causality="parameter" variability="fixed" unit="m" min="0" start="1"/>
    <Float64 name="r2" valueReference="18" description="Length of link 2" causality="parameter" variability="fixed" unit="m" min="0" start="0.8"/>
    <Float64 name="J1m" valueReference="19" description="Motor inertia of joint 1 (joint side)" causality="parameter" variability="fixed" unit="kg.m2" min="0" start="1"/>
    <Float64 name="J2m" valueReference="20" description="Motor inertia of joint 2 (joint side)" causality="parameter" variability="fixed" unit="kg.m2" min="0" start="1"/>
    <Float64 name="J1g" valueReference="21" description="Gear inertia of joint 1 (joint side)" causality="parameter" variability="fixed" unit="kg.m2" min="0" start="4"/>
    <Float64 name="J2g" valueReference="22" description="Gear inertia of joint 2 (joint side)" causality="parameter" variability="fixed" unit="kg.m2" min="0" start="4"/>
    <Float64 name="g" valueReference="23" description="Gravity (0: the arm moves in the horizontal plane)" causality="parameter" variability="fixed" unit="m/s2" start="0"/>
    <Int32 name="model1" valueReference="24" description="Joint 1 phenomenon: 0 rigid, 1 friction, 2 backlash, 3 flexible" causality="parameter" variability="fixed" min="0" max="3" start="0"/>
    <Int32 name="model2" valueReference="25" description="Joint 2 phenomenon: 0 rigid, 1 friction, 2 backlash, 3 flexible" causality="parameter" variability="fixed" min="0" max="3" start="0"/>
    <Float64 name="Kc1" valueReference="26" description="Coulomb friction level of joint 1" causality="parameter" variability="fixed" unit="N.m" min="0" start="5"/>
    <Float64 name="Kc2" valueReference="27" description="Coulomb friction level of joint 2" causality="parameter" variability="fixed" unit="N.m" min="0" start="5"/>
    <Float64 name="Bv1" valueReference="28" description="Viscous friction of joint 1" causality="parameter" variability="fixed" unit="N.m.s/rad" min="0" start="0.5"/>
    <Float64 name="Bv2" valueReference="29" description="Viscous friction of joint 2" causality="parameter" variability="fixed" unit="N.m.s/rad" min="0" start="0.5"/>
    <Float64 name="Fs1" valueReference="30" description="Static friction level of joint 1 (&gt;= Kc1; Fs &gt; Kc is stiction)" causality="parameter" variability="fixed" unit="N.m" min="0" start="5"/>
    <Float64 name="Fs2" valueReference="31" description="Static friction level of joint 2 (&gt;= Kc2; Fs &gt; Kc is stiction)" causality="parameter" variability="fixed" unit="N.m" min="0" start="5"/>
    <Float64 name="h1" valueReference="32" description="Total backlash free play of joint 1" causality="parameter" variability="fixed" unit="rad" min="0" start="0.018"/>
    <Float64 name="h2" valueReference="33" description="Total backlash free play of joint 2" causality="parameter" variability="fixed" unit="rad" min="0" start="0.018"/>
    <Float64 name="eps1" valueReference="34" description="Restitution coefficient of the backlash impacts of joint 1 (0 inelastic, 1 elastic)" causality="parameter" variability="fixed" unit="1" min="0" max="1" start="0.8"/>
    <Float64 name="eps2" valueReference="35" description="Restitution coefficient of the backlash impacts of joint 2 (0 inelastic, 1 elastic)" causality="parameter" variability="fixed" unit="1" min="0" max="1" start="0.8"/>
    <Float64 name="Km1" valueReference="36" description="Transmission stiffness of flexible joint 1" causality="parameter" variability="fixed" unit="N.m/rad" min="0" start="20000"/>
    <Float64 name="Km2" valueReference="37" description="Transmission stiffness of flexible joint 2" causality="parameter" variability="fixed" unit="N.m/rad" min="0" start="20000"/>
    <Float64 name="Bm1" valueReference="38" description="Motor damping of flexible joint 1" causality="parameter" variability="fixed" unit="N.m.s/rad" min="0" start="100"/>
    <Float64 name="Bm2" valueReference="39" description="Motor damping of flexible joint 2" causality="parameter" variability="fixed" unit="N.m.s/rad" min="0" start="100"/>
    <Boolean name="decoupled" valueReference="40" description="The describing function&apos;s decoupled plant: no Coriolis/centrifugal or gravity terms, constant diagonal inertia" causality="parameter" variability="fixed" start="false"/>
    <Float64 name="q1_0" valueReference="41" description="Initial link angle of joint 1" causality="parameter" variability="fixed" unit="rad" start="0"/>
    <Float64 name="q2_0" valueReference="42" description="Initial link angle of joint 2" causality="parameter" variability="fixed" unit="rad" start="0"/>
    <Float64 name="dq1_0" valueReference="43" description="Initial link velocity of joint 1" causality="parameter" variability="fixed" unit="rad/s" start="0"/>
    <Float64 name="dq2_0" valueReference="44" description="Initial link velocity of joint 2" causality="parameter" variability="fixed" unit="rad/s" start="0"/>
    <Float64 name="rtol" valueReference="45" description="Relative tolerance of the internal Dormand-Prince 5(4) integrator" causality="parameter" variability="fixed" unit="1" min="0" max="0.1" start="1e-8"/>
    <Float64 name="atol" valueReference="46" description="Absolute tolerance of the internal integrator (on angles and velocities)" causality="parameter" variability="fixed" unit="1" min="0" start="1e-10"/>
    <Float64 name="h_max" valueReference="47" description="Largest internal step" causality="parameter" variability="fixed" unit="s" min="0" start="0.01"/>
    <Int32 name="max_steps" valueReference="48" description="Internal steps allowed per doStep; past it doStep returns fmi2Discard" causality="parameter" variability="fixed" min="1" start="100000"/>
    <Float64 name="qrel1" valueReference="49" description="Motor angle of joint 1 relative to its link, qm1 - q1 (the position in the play, the spring&apos;s deflection; 0, or +-h1/2 in backlash contact, where the motor is locked to the link, and a value set there is ignored)" causality="local" variability="continuous" unit="rad"/>
    <Float64 name="qrel2" valueReference="50" description="Motor angle of joint 2 relative to its link, qm2 - q2 (the position in the play, the spring&apos;s deflection; 0, or +-h2/2 in backlash contact, where the motor is locked to the link, and a value set there is ignored)" causality="local" variability="continuous" unit="rad"/>
    <Float64 name="dqrel1" valueReference="51" description="Motor velocity of joint 1 relative to its link, dqm1 - dq1 (0 where the motor is locked to the link)" causality="local" variability="continuous" unit="rad/s" derivative="49"/>
    <Float64 name="dqrel2" valueReference="52" description="Motor velocity of joint 2 relative to its link, dqm2 - dq2 (0 where the motor is locked to the link)" causality="local" variability="continuous" unit="rad/s" derivative="50"/>
    <Float64 name="ddqrel1" valueReference="53" description="Motor acceleration of joint 1 relative to its link, ddqm1 - ddq1 (0 where the motor is locked to the link)" causality="local" variability="continuous" unit="rad/s2" derivative="51"/>
    <Float64 name="ddqrel2" valueReference="54" description="Motor acceleration of joint 2 relative to its link, ddqm2 - ddq2 (0 where the motor is locked to the link)" causality="local" variability="continuous" unit="rad/s2" derivative="52"/>
    <Float64 name="eventIndicator[1]" valueReference="56" description="Event indicator of Model Exchange (a sign change is a state event)" causality="local" variability="continuous"/>
    <Float64 name="eventIndicator[2]" valueReference="57" description="Event indicator of Model Exchange (a sign change is a state event)" causality="local" variability="continuous"/>
    <Float64 name="eventIndicator[3]" valueReference="58" description="Event indicator of Model Exchange (a sign change is a state event)" causality="local" variability="continuous"/>
    <Float64 name="eventIndicator[4]" valueReference="59" description="Event indicator of Model Exchange (a sign change is a state event)" causality="local" variability="continuous"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies="2"/>
    <Output valueReference="3" dependencies="3"/>
    <Output valueReference="4" dependencies="4"/>
    <Output valueReference="5" dependencies="5"/>
    <Output valueReference="6" dependencies="0 1 2 3 4 5 49 50"/>
    <Output valueReference="7" dependencies="0 1 2 3 4 5 49 50"/>
    <Output valueReference="8" dependencies="2 49"/>
    <Output valueReference="9" dependencies="3 50"/>
    <Output valueReference="10" dependencies="4 51"/>
    <Output valueReference="11" dependencies="5 52"/>
    <Output valueReference="12" dependencies="2 3 4 5 49 50 51 52"/>
    <Output valueReference="13" dependencies=""/>
    <Output valueReference="14" dependencies=""/>
    <ContinuousStateDerivative valueReference="4" dependencies="4"/>
    <ContinuousStateDerivative valueReference="5" dependencies="5"/>
    <ContinuousStateDerivative valueReference="6" dependencies="0 1 2 3 4 5 49 50"/>
    <ContinuousStateDerivative valueReference="7" dependencies="0 1 2 3 4 5 49 50"/>
    <ContinuousStateDerivative valueReference="51" dependencies="51"/>
    <ContinuousStateDerivative valueReference="52" dependencies="52"/>
    <ContinuousStateDerivative valueReference="53" dependencies="0 1 2 3 4 5 49 50 51"/>
    <ContinuousStateDerivative valueReference="54" dependencies="0 1 2 3 4 5 49 50 52"/>
    <InitialUnknown valueReference="2" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <InitialUnknown valueReference="3" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <InitialUnknown valueReference="4" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <InitialUnknown valueReference="5" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <InitialUnknown valueReference="6" dependencies="0 1 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <InitialUnknown valueReference="7" dependencies="0 1 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <InitialUnknown valueReference="8" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <InitialUnknown valueReference="9" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <InitialUnknown valueReference="10" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <InitialUnknown valueReference="11" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <InitialUnknown valueReference="12" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <InitialUnknown valueReference="13" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <InitialUnknown valueReference="14" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <InitialUnknown valueReference="49" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <InitialUnknown valueReference="50" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <InitialUnknown valueReference="51" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <InitialUnknown valueReference="52" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <InitialUnknown valueReference="53" dependencies="0 1 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <InitialUnknown valueReference="54" dependencies="0 1 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48"/>
    <EventIndicator valueReference="56"/>
    <EventIndicator valueReference="57"/>
    <EventIndicator valueReference="58"/>
    <EventIndicator valueReference="59"/>
  </ModelStructure>
</fmiModelDescription>
