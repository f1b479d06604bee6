<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="PendulumPlant"
  guid="{0f713266-b199-52de-8e74-f6503526423c}"
  description="Three inverted pendulums coupled by two springs: J_i qddot_i + D_i qdot_i + g_i(q) = u_i + d_i, g = dU/dq (Section IV of the RISE paper, Table I). Inputs u and d_ext are held over each communication step; the sinusoidal disturbance is evaluated in continuous time and the ODE is integrated with an adaptive Dormand-Prince 5(4) method to the communication point."
  author="rise-fmu developers"
  version="0.1.0"
  license="MIT OR Apache-2.0"
  generationTool="rise-fmu fmi-export 0.1.0"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="PendulumPlant" canHandleVariableCommunicationStepSize="true" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <UnitDefinitions>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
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
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Initialisation, steps and state changes"/>
    <Category name="logStatusWarning" description="Warnings, e.g. gains outside the stability certificate"/>
    <Category name="logStatusDiscard" description="Calls that were discarded"/>
    <Category name="logStatusError" description="Errors: illegal calls, bad arguments, refused parameters"/>
    <Category name="logStatusFatal" description="Fatal errors: internal faults"/>
    <Category name="logFmiCall" description="Every FMI function call with its arguments"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="20" tolerance="1e-10" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="u[1]" valueReference="0" description="Control torque, held over the step" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="u[2]" valueReference="1" description="Control torque, held over the step" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="u[3]" valueReference="2" description="Control torque, held over the step" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="d_ext[1]" valueReference="3" description="Extra disturbance torque, added to d, held over the step" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="d_ext[2]" valueReference="4" description="Extra disturbance torque, added to d, held over the step" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="d_ext[3]" valueReference="5" description="Extra disturbance torque, added to d, held over the step" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="q[1]" valueReference="6" description="Deflection angle from the upright" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="q[2]" valueReference="7" description="Deflection angle from the upright" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="q[3]" valueReference="8" description="Deflection angle from the upright" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="qdot[1]" valueReference="9" description="Angular velocity" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="qdot[2]" valueReference="10" description="Angular velocity" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="qdot[3]" valueReference="11" description="Angular velocity" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="d[1]" valueReference="12" description="Total disturbance torque acting now: dist_amp sin(dist_omega t + dist_phase) + d_ext" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="d[2]" valueReference="13" description="Total disturbance torque acting now: dist_amp sin(dist_omega t + dist_phase) + d_ext" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="d[3]" valueReference="14" description="Total disturbance torque acting now: dist_amp sin(dist_omega t + dist_phase) + d_ext" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="q0[1]" valueReference="15" description="Initial angle" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.6"/>
    </ScalarVariable>
    <ScalarVariable name="q0[2]" valueReference="16" description="Initial angle" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.4"/>
    </ScalarVariable>
    <ScalarVariable name="q0[3]" valueReference="17" description="Initial angle" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="-0.2"/>
    </ScalarVariable>
    <ScalarVariable name="qdot0[1]" valueReference="18" description="Initial angular velocity" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="qdot0[2]" valueReference="19" description="Initial angular velocity" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="qdot0[3]" valueReference="20" description="Initial angular velocity" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="dist_amp[1]" valueReference="21" description="Amplitude of the sinusoidal disturbance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="6"/>
    </ScalarVariable>
    <ScalarVariable name="dist_amp[2]" valueReference="22" description="Amplitude of the sinusoidal disturbance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="dist_amp[3]" valueReference="23" description="Amplitude of the sinusoidal disturbance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="8"/>
    </ScalarVariable>
    <ScalarVariable name="dist_omega[1]" valueReference="24" description="Angular frequency of the sinusoidal disturbance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="dist_omega[2]" valueReference="25" description="Angular frequency of the sinusoidal disturbance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="dist_omega[3]" valueReference="26" description="Angular frequency of the sinusoidal disturbance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="dist_phase[1]" valueReference="27" description="Phase of the sinusoidal disturbance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="dist_phase[2]" valueReference="28" description="Phase of the sinusoidal disturbance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="dist_phase[3]" valueReference="29" description="Phase of the sinusoidal disturbance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="m[1]" valueReference="30" description="Mass of the pendulum rod (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="m[2]" valueReference="31" description="Mass of the pendulum rod (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="0.2"/>
    </ScalarVariable>
    <ScalarVariable name="m[3]" valueReference="32" description="Mass of the pendulum rod (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="m0[1]" valueReference="33" description="Point mass on the pendulum (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="0.6"/>
    </ScalarVariable>
    <ScalarVariable name="m0[2]" valueReference="34" description="Point mass on the pendulum (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="0.7"/>
    </ScalarVariable>
    <ScalarVariable name="m0[3]" valueReference="35" description="Point mass on the pendulum (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="0.8"/>
    </ScalarVariable>
    <ScalarVariable name="l[1]" valueReference="36" description="Length of the pendulum (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.75"/>
    </ScalarVariable>
    <ScalarVariable name="l[2]" valueReference="37" description="Length of the pendulum (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.75"/>
    </ScalarVariable>
    <ScalarVariable name="l[3]" valueReference="38" description="Length of the pendulum (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.75"/>
    </ScalarVariable>
    <ScalarVariable name="l0[1]" valueReference="39" description="Distance from the pendulum base to the point mass (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.375"/>
    </ScalarVariable>
    <ScalarVariable name="l0[2]" valueReference="40" description="Distance from the pendulum base to the point mass (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.375"/>
    </ScalarVariable>
    <ScalarVariable name="l0[3]" valueReference="41" description="Distance from the pendulum base to the point mass (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.375"/>
    </ScalarVariable>
    <ScalarVariable name="D[1]" valueReference="42" description="Viscous friction coefficient of the joint (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="D[2]" valueReference="43" description="Viscous friction coefficient of the joint (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="D[3]" valueReference="44" description="Viscous friction coefficient of the joint (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="k_L" valueReference="45" description="Stiffness of the left spring (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" start="20"/>
    </ScalarVariable>
    <ScalarVariable name="k_R" valueReference="46" description="Stiffness of the right spring (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" start="20"/>
    </ScalarVariable>
    <ScalarVariable name="l_L0" valueReference="47" description="Rest length of the left spring (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="l_R0" valueReference="48" description="Rest length of the right spring (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="l_L1" valueReference="49" description="Left spring: attachment distance from base 1 (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.4"/>
    </ScalarVariable>
    <ScalarVariable name="l_L2" valueReference="50" description="Left spring: attachment distance from base 2 (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.4"/>
    </ScalarVariable>
    <ScalarVariable name="l_R2" valueReference="51" description="Right spring: attachment distance from base 2 (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.4"/>
    </ScalarVariable>
    <ScalarVariable name="l_R3" valueReference="52" description="Right spring: attachment distance from base 3 (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.4"/>
    </ScalarVariable>
    <ScalarVariable name="x_L" valueReference="53" description="Distance between the bases 1 and 2 (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="x_R" valueReference="54" description="Distance between the bases 2 and 3 (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="55" description="Gravity acceleration (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="9.81"/>
    </ScalarVariable>
    <ScalarVariable name="tolerance" valueReference="56" description="Relative and absolute tolerance of the adaptive Dormand-Prince 5(4) integrator (a tighter tolerance from fmi2SetupExperiment wins)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1e-10"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies="4"/>
      <Unknown index="14" dependencies="5"/>
      <Unknown index="15" dependencies="6"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="7" dependencies="16"/>
      <Unknown index="8" dependencies="17"/>
      <Unknown index="9" dependencies="18"/>
      <Unknown index="10" dependencies="19"/>
      <Unknown index="11" dependencies="20"/>
      <Unknown index="12" dependencies="21"/>
      <Unknown index="13" dependencies="4 22 25 28"/>
      <Unknown index="14" dependencies="5 23 26 29"/>
      <Unknown index="15" dependencies="6 24 27 30"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
