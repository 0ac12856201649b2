<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Robot2R" guid="{59433024-8990-7ca1-d940-8382c151ae16}" description="Planar 2R robot arm with friction, dynamic backlash with impacts, or flexibility at each joint" author="jointdf" version="0.1.0" generationTool="jointdf fmi2-export 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="4">
  <ModelExchange modelIdentifier="Robot2R" needsExecutionTool="false" completedIntegratorStepNotNeeded="true" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
  <CoSimulation modelIdentifier="Robot2R" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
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
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="tau1" valueReference="0" description="Motor torque of joint 1" causality="input" variability="continuous">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="tau2" valueReference="1" description="Motor torque of joint 2" causality="input" variability="continuous">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="q1" valueReference="2" description="Link angle of joint 1" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="q2" valueReference="3" description="Link angle of joint 2" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="dq1" valueReference="4" description="Link velocity of joint 1" causality="output" variability="continuous">
      <Real derivative="3" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="dq2" valueReference="5" description="Link velocity of joint 2" causality="output" variability="continuous">
      <Real derivative="4" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="ddq1" valueReference="6" description="Link acceleration of joint 1 (depends directly on the torques)" causality="output" variability="continuous">
      <Real derivative="5" unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="ddq2" valueReference="7" description="Link acceleration of joint 2 (depends directly on the torques)" causality="output" variability="continuous">
      <Real derivative="6" unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="qm1" valueReference="8" description="Motor angle of joint 1 (the link angle for rigid and friction joints, +-h1/2 from it in backlash contact)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="qm2" valueReference="9" description="Motor angle of joint 2 (the link angle for rigid and friction joints, +-h2/2 from it in backlash contact)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="dqm1" valueReference="10" description="Motor velocity of joint 1 (the link velocity for rigid and friction joints and in backlash contact)" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="dqm2" valueReference="11" description="Motor velocity of joint 2 (the link velocity for rigid and friction joints and in backlash contact)" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="energy" valueReference="12" description="Kinetic + spring + gravity potential energy" causality="output" variability="continuous">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="impacts1" valueReference="13" description="Backlash impacts of joint 1 so far" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="impacts2" valueReference="14" description="Backlash impacts of joint 2 so far" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="m1" valueReference="15" description="Tip mass of link 1" causality="parameter" variability="fixed">
      <Real start="0.5" unit="kg" min="0"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="m2" valueReference="16" description="Tip mass of link 2" causality="parameter" variability="fixed">
      <Real start="6.25" unit="kg" min="0"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="r1" valueReference="17" description="Length of link 1" causality="parameter" variability="fixed">
      <Real start="1" unit="m" min="0"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="r2" valueReference="18" description="Length of link 2" causality="parameter" variability="fixed">
      <Real start="0.8" unit="m" min="0"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="J1m" valueReference="19" description="Motor inertia of joint 1 (joint side)" causality="parameter" variability="fixed">
      <Real start="1" unit="kg.m2" min="0"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="J2m" valueReference="20" description="Motor inertia of joint 2 (joint side)" causality="parameter" variability="fixed">
      <Real start="1" unit="kg.m2" min="0"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="J1g" valueReference="21" description="Gear inertia of joint 1 (joint side)" causality="parameter" variability="fixed">
      <Real start="4" unit="kg.m2" min="0"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="J2g" valueReference="22" description="Gear inertia of joint 2 (joint side)" causality="parameter" variability="fixed">
      <Real start="4" unit="kg.m2" min="0"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="g" valueReference="23" description="Gravity (0: the arm moves in the horizontal plane)" causality="parameter" variability="fixed">
      <Real start="0" unit="m/s2"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="model1" valueReference="24" description="Joint 1 phenomenon: 0 rigid, 1 friction, 2 backlash, 3 flexible" causality="parameter" variability="fixed">
      <Integer start="0" min="0" max="3"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="model2" valueReference="25" description="Joint 2 phenomenon: 0 rigid, 1 friction, 2 backlash, 3 flexible" causality="parameter" variability="fixed">
      <Integer start="0" min="0" max="3"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="Kc1" valueReference="26" description="Coulomb friction level of joint 1" causality="parameter" variability="fixed">
      <Real start="5" unit="N.m" min="0"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="Kc2" valueReference="27" description="Coulomb friction level of joint 2" causality="parameter" variability="fixed">
      <Real start="5" unit="N.m" min="0"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="Bv1" valueReference="28" description="Viscous friction of joint 1" causality="parameter" variability="fixed">
      <Real start="0.5" unit="N.m.s/rad" min="0"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="Bv2" valueReference="29" description="Viscous friction of joint 2" causality="parameter" variability="fixed">
      <Real start="0.5" unit="N.m.s/rad" min="0"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="Fs1" valueReference="30" description="Static friction level of joint 1 (&gt;= Kc1; Fs &gt; Kc is stiction)" causality="parameter" variability="fixed">
      <Real start="5" unit="N.m" min="0"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="Fs2" valueReference="31" description="Static friction level of joint 2 (&gt;= Kc2; Fs &gt; Kc is stiction)" causality="parameter" variability="fixed">
      <Real start="5" unit="N.m" min="0"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="h1" valueReference="32" description="Total backlash free play of joint 1" causality="parameter" variability="fixed">
      <Real start="0.018" unit="rad" min="0"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="h2" valueReference="33" description="Total backlash free play of joint 2" causality="parameter" variability="fixed">
      <Real start="0.018" unit="rad" min="0"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="eps1" valueReference="34" description="Restitution coefficient of the backlash impacts of joint 1 (0 inelastic, 1 elastic)" causality="parameter" variability="fixed">
      <Real start="0.8" unit="1" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="eps2" valueReference="35" description="Restitution coefficient of the backlash impacts of joint 2 (0 inelastic, 1 elastic)" causality="parameter" variability="fixed">
      <Real start="0.8" unit="1" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="Km1" valueReference="36" description="Transmission stiffness of flexible joint 1" causality="parameter" variability="fixed">
      <Real start="20000" unit="N.m/rad" min="0"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="Km2" valueReference="37" description="Transmission stiffness of flexible joint 2" causality="parameter" variability="fixed">
      <Real start="20000" unit="N.m/rad" min="0"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="Bm1" valueReference="38" description="Motor damping of flexible joint 1" causality="parameter" variability="fixed">
      <Real start="100" unit="N.m.s/rad" min="0"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="Bm2" valueReference="39" description="Motor damping of flexible joint 2" causality="parameter" variability="fixed">
      <Real start="100" unit="N.m.s/rad" min="0"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="decoupled" valueReference="40" description="The describing function&apos;s decoupled plant: no Coriolis/centrifugal or gravity terms, constant diagonal inertia" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="q1_0" valueReference="41" description="Initial link angle of joint 1" causality="parameter" variability="fixed">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="q2_0" valueReference="42" description="Initial link angle of joint 2" causality="parameter" variability="fixed">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="dq1_0" valueReference="43" description="Initial link velocity of joint 1" causality="parameter" variability="fixed">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="dq2_0" valueReference="44" description="Initial link velocity of joint 2" causality="parameter" variability="fixed">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="rtol" valueReference="45" description="Relative tolerance of the internal Dormand-Prince 5(4) integrator" causality="parameter" variability="fixed">
      <Real start="1e-8" unit="1" min="0" max="0.1"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="atol" valueReference="46" description="Absolute tolerance of the internal integrator (on angles and velocities)" causality="parameter" variability="fixed">
      <Real start="1e-10" unit="1" min="0"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="h_max" valueReference="47" description="Largest internal step" causality="parameter" variability="fixed">
      <Real start="0.01" unit="s" min="0"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="max_steps" valueReference="48" description="Internal steps allowed per doStep; past it doStep returns fmi2Discard" causality="parameter" variability="fixed">
      <Integer start="100000" min="1"/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="qrel1" valueReference="49" description="Motor angle of joint 1 relative to its link, qm1 - q1 (the position in the play, the spring&apos;s deflection; 0, or +-h1/2 in backlash contact, where the motor is locked to the link, and a value set there is ignored)" causality="local" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="qrel2" valueReference="50" description="Motor angle of joint 2 relative to its link, qm2 - q2 (the position in the play, the spring&apos;s deflection; 0, or +-h2/2 in backlash contact, where the motor is locked to the link, and a value set there is ignored)" causality="local" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable name="dqrel1" valueReference="51" description="Motor velocity of joint 1 relative to its link, dqm1 - dq1 (0 where the motor is locked to the link)" causality="local" variability="continuous">
      <Real derivative="50" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable name="dqrel2" valueReference="52" description="Motor velocity of joint 2 relative to its link, dqm2 - dq2 (0 where the motor is locked to the link)" causality="local" variability="continuous">
      <Real derivative="51" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable name="ddqrel1" valueReference="53" description="Motor acceleration of joint 1 relative to its link, ddqm1 - ddq1 (0 where the motor is locked to the link)" causality="local" variability="continuous">
      <Real derivative="52" unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 55 -->
    <ScalarVariable name="ddqrel2" valueReference="54" description="Motor acceleration of joint 2 relative to its link, ddqm2 - ddq2 (0 where the motor is locked to the link)" causality="local" variability="continuous">
      <Real derivative="53" unit="rad/s2"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="3"/>
      <Unknown index="4" dependencies="4"/>
      <Unknown index="5" dependencies="5"/>
      <Unknown index="6" dependencies="6"/>
      <Unknown index="7" dependencies="1 2 3 4 5 6 50 51"/>
      <Unknown index="8" dependencies="1 2 3 4 5 6 50 51"/>
      <Unknown index="9" dependencies="3 50"/>
      <Unknown index="10" dependencies="4 51"/>
      <Unknown index="11" dependencies="5 52"/>
      <Unknown index="12" dependencies="6 53"/>
      <Unknown index="13" dependencies="3 4 5 6 50 51 52 53"/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="5" dependencies="5"/>
      <Unknown index="6" dependencies="6"/>
      <Unknown index="7" dependencies="1 2 3 4 5 6 50 51"/>
      <Unknown index="8" dependencies="1 2 3 4 5 6 50 51"/>
      <Unknown index="52" dependencies="52"/>
      <Unknown index="53" dependencies="53"/>
      <Unknown index="54" dependencies="1 2 3 4 5 6 50 51 52"/>
      <Unknown index="55" dependencies="1 2 3 4 5 6 50 51 53"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3" dependencies="16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
      <Unknown index="4" dependencies="16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
      <Unknown index="5" dependencies="16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
      <Unknown index="6" dependencies="16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
      <Unknown index="7" dependencies="1 2 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
      <Unknown index="8" dependencies="1 2 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
      <Unknown index="9" dependencies="16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
      <Unknown index="10" dependencies="16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
      <Unknown index="11" dependencies="16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
      <Unknown index="12" dependencies="16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
      <Unknown index="13" dependencies="16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
      <Unknown index="14" dependencies="16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
      <Unknown index="15" dependencies="16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
      <Unknown index="50" dependencies="16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
      <Unknown index="51" dependencies="16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
      <Unknown index="52" dependencies="16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
      <Unknown index="53" dependencies="16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
      <Unknown index="54" dependencies="1 2 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
      <Unknown index="55" dependencies="1 2 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
