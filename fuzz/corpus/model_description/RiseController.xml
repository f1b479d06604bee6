<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="RiseController"
  guid="{7bfb349f-dfe6-50f7-9906-1a591e837bda}"
  description="Decentralised RISE controller u = -K1 s - K2 e - z, dz/dt = K_I s + K3 e + K_rho sign(s) (PID when K_rho = 0) and sliding-mode controller u = -K1 s - K_rho sign(s), with s = de/dt + alpha e, e = q - q_d. Sampled-data semantics: Inputs are held over a communication step [t_k, t_k + h]. At t_k the controller reads q, qdot and q_d(t_k), qdot_d(t_k); its integrator takes the elapsed step with the current sample (backward Euler): z_k = z_(k-1) + h_(k-1) (K_I s_k + K3 e_k + K_rho sign(s_k)), z_0 = 0, sign(0) = 0, h_(k-1) = t_k - t_(k-1); then u_k = -K1 s_k - K2 e_k - z_k (RISE; PID when K_rho = 0) or u_k = -K1 s_k - K_rho sign(s_k) (SlidingMode), with e = q - q_d and s = (qdot - qdot_d) + alpha e. u, e, s and z follow new inputs at once (direct feedthrough); fmi2DoStep commits z_k."
  author="rise-fmu developers"
  version="0.1.0"
  license="MIT OR Apache-2.0"
  generationTool="rise-fmu fmi-export 0.1.0"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="RiseController" canHandleVariableCommunicationStepSize="true" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <UnitDefinitions>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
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
    <Unit name="N.m/rad2">
      <BaseUnit kg="1" m="2" s="-2" rad="-2"/>
    </Unit>
    <Unit name="N.m/s">
      <BaseUnit kg="1" m="2" s="-3"/>
    </Unit>
    <Unit name="N.m/s2">
      <BaseUnit kg="1" m="2" s="-4"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Law" description="Control law">
      <Enumeration>
        <Item name="RISE" value="1" description="Robust integral of the sign of the error, eqs. (11)-(12); PID when K_rho = 0"/>
        <Item name="SlidingMode" value="2" description="Conventional sliding-mode controller, eq. (53)"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="Reference" description="Source of the reference trajectory q_d">
      <Enumeration>
        <Item name="zero" value="1" description="q_d = 0: stabilisation"/>
        <Item name="sinusoid" value="2" description="q_d = ref_amp sin(ref_omega t + ref_phase)"/>
        <Item name="external" value="3" description="q_d and qdot_d from the inputs"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Initialisation, steps and state changes"/>
    <Category name="logStatusWarning" description="Warnings, e.g. gains outside the stability certificate"/>
    <Category name="logStatusDiscard" description="Calls that were discarded"/>
    <Category name="logStatusError" description="Errors: illegal calls, bad arguments, refused parameters"/>
    <Category name="logStatusFatal" description="Fatal errors: internal faults"/>
    <Category name="logFmiCall" description="Every FMI function call with its arguments"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="20" tolerance="1e-6" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="q[1]" valueReference="0" description="Measured angle" causality="input" variability="continuous">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="q[2]" valueReference="1" description="Measured angle" causality="input" variability="continuous">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="q[3]" valueReference="2" description="Measured angle" causality="input" variability="continuous">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="qdot[1]" valueReference="3" description="Measured angular velocity" causality="input" variability="continuous">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="qdot[2]" valueReference="4" description="Measured angular velocity" causality="input" variability="continuous">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="qdot[3]" valueReference="5" description="Measured angular velocity" causality="input" variability="continuous">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="q_d[1]" valueReference="6" description="Desired angle (used only when reference = external)" causality="input" variability="continuous">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="q_d[2]" valueReference="7" description="Desired angle (used only when reference = external)" causality="input" variability="continuous">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="q_d[3]" valueReference="8" description="Desired angle (used only when reference = external)" causality="input" variability="continuous">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="qdot_d[1]" valueReference="9" description="Desired angular velocity (used only when reference = external)" causality="input" variability="continuous">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="qdot_d[2]" valueReference="10" description="Desired angular velocity (used only when reference = external)" causality="input" variability="continuous">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="qdot_d[3]" valueReference="11" description="Desired angular velocity (used only when reference = external)" causality="input" variability="continuous">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="u[1]" valueReference="12" description="Control torque" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="u[2]" valueReference="13" description="Control torque" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="u[3]" valueReference="14" description="Control torque" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="e[1]" valueReference="15" description="Position error q - q_d (q tilde)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="e[2]" valueReference="16" description="Position error q - q_d (q tilde)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="e[3]" valueReference="17" description="Position error q - q_d (q tilde)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="s[1]" valueReference="18" description="Sliding variable s = (qdot - qdot_d) + alpha (q - q_d)" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="s[2]" valueReference="19" description="Sliding variable s = (qdot - qdot_d) + alpha (q - q_d)" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="s[3]" valueReference="20" description="Sliding variable s = (qdot - qdot_d) + alpha (q - q_d)" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="z[1]" valueReference="21" description="RISE integrator state z (zero for SlidingMode)" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="z[2]" valueReference="22" description="RISE integrator state z (zero for SlidingMode)" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="z[3]" valueReference="23" description="RISE integrator state z (zero for SlidingMode)" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="law" valueReference="24" description="Control law: RISE (eqs. 11-12; PID when K_rho = 0) or SlidingMode (eq. 53)" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="Law" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="reference" valueReference="25" description="Reference trajectory q_d: zero (stabilisation), sinusoid, or external (inputs q_d, qdot_d)" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="Reference" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="ref_amp[1]" valueReference="26" description="Amplitude of the sinusoidal reference" causality="parameter" variability="tunable" initial="exact">
      <Real unit="rad" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="ref_amp[2]" valueReference="27" description="Amplitude of the sinusoidal reference" causality="parameter" variability="tunable" initial="exact">
      <Real unit="rad" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="ref_amp[3]" valueReference="28" description="Amplitude of the sinusoidal reference" causality="parameter" variability="tunable" initial="exact">
      <Real unit="rad" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="ref_omega[1]" valueReference="29" description="Angular frequency of the sinusoidal reference" causality="parameter" variability="tunable" initial="exact">
      <Real unit="rad/s" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="ref_omega[2]" valueReference="30" description="Angular frequency of the sinusoidal reference" causality="parameter" variability="tunable" initial="exact">
      <Real unit="rad/s" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="ref_omega[3]" valueReference="31" description="Angular frequency of the sinusoidal reference" causality="parameter" variability="tunable" initial="exact">
      <Real unit="rad/s" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="ref_phase[1]" valueReference="32" description="Phase of the sinusoidal reference" causality="parameter" variability="tunable" initial="exact">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="ref_phase[2]" valueReference="33" description="Phase of the sinusoidal reference" causality="parameter" variability="tunable" initial="exact">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="ref_phase[3]" valueReference="34" description="Phase of the sinusoidal reference" causality="parameter" variability="tunable" initial="exact">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="alpha" valueReference="35" description="Sliding-variable slope alpha &gt; 0" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1/s" min="0" start="10"/>
    </ScalarVariable>
    <ScalarVariable name="K1[1]" valueReference="36" description="Gain on s (diagonal of K1)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m.s/rad" min="0" start="10"/>
    </ScalarVariable>
    <ScalarVariable name="K1[2]" valueReference="37" description="Gain on s (diagonal of K1)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m.s/rad" min="0" start="10"/>
    </ScalarVariable>
    <ScalarVariable name="K1[3]" valueReference="38" description="Gain on s (diagonal of K1)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m.s/rad" min="0" start="10"/>
    </ScalarVariable>
    <ScalarVariable name="K2[1]" valueReference="39" description="Gain on the position error (diagonal of K2)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m/rad" min="0" start="10"/>
    </ScalarVariable>
    <ScalarVariable name="K2[2]" valueReference="40" description="Gain on the position error (diagonal of K2)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m/rad" min="0" start="10"/>
    </ScalarVariable>
    <ScalarVariable name="K2[3]" valueReference="41" description="Gain on the position error (diagonal of K2)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m/rad" min="0" start="10"/>
    </ScalarVariable>
    <ScalarVariable name="K3[1]" valueReference="42" description="Integral gain on the position error (diagonal of K3)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m/(rad.s)" min="0" start="25"/>
    </ScalarVariable>
    <ScalarVariable name="K3[2]" valueReference="43" description="Integral gain on the position error (diagonal of K3)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m/(rad.s)" min="0" start="25"/>
    </ScalarVariable>
    <ScalarVariable name="K3[3]" valueReference="44" description="Integral gain on the position error (diagonal of K3)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m/(rad.s)" min="0" start="25"/>
    </ScalarVariable>
    <ScalarVariable name="K_I[1]" valueReference="45" description="Integral gain on s (diagonal of K_I)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m/rad" min="0" start="30"/>
    </ScalarVariable>
    <ScalarVariable name="K_I[2]" valueReference="46" description="Integral gain on s (diagonal of K_I)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m/rad" min="0" start="30"/>
    </ScalarVariable>
    <ScalarVariable name="K_I[3]" valueReference="47" description="Integral gain on s (diagonal of K_I)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m/rad" min="0" start="30"/>
    </ScalarVariable>
    <ScalarVariable name="K_rho[1]" valueReference="48" description="Gain of the sign term (diagonal of K_rho; 0 gives PID)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m/s" min="0" start="120"/>
    </ScalarVariable>
    <ScalarVariable name="K_rho[2]" valueReference="49" description="Gain of the sign term (diagonal of K_rho; 0 gives PID)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m/s" min="0" start="120"/>
    </ScalarVariable>
    <ScalarVariable name="K_rho[3]" valueReference="50" description="Gain of the sign term (diagonal of K_rho; 0 gives PID)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m/s" min="0" start="120"/>
    </ScalarVariable>
    <ScalarVariable name="strict_certificate" valueReference="51" description="false: gains that violate Proposition 1's certificate are logged as warnings (status fmi2Warning, category logStatusWarning) and the run goes on; true: fmi2ExitInitializationMode refuses them with fmi2Error, naming the violated conditions" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="cert_M[1]" valueReference="52" description="Certificate: diagonal of the plant's inertia matrix M = diag(J_i) (Property 1; lambda_m{M}, lambda_M{M} are its extremes). Default: Table I" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0" start="0.103125"/>
    </ScalarVariable>
    <ScalarVariable name="cert_M[2]" valueReference="53" description="Certificate: diagonal of the plant's inertia matrix M = diag(J_i) (Property 1; lambda_m{M}, lambda_M{M} are its extremes). Default: Table I" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0" start="0.1359375"/>
    </ScalarVariable>
    <ScalarVariable name="cert_M[3]" valueReference="54" description="Certificate: diagonal of the plant's inertia matrix M = diag(J_i) (Property 1; lambda_m{M}, lambda_M{M} are its extremes). Default: Table I" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0" start="0.16875"/>
    </ScalarVariable>
    <ScalarVariable name="cert_D[1]" valueReference="55" description="Certificate: diagonal of the plant's friction matrix D (lambda_m{D}, lambda_M{D} are its extremes). Default: Table I" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="cert_D[2]" valueReference="56" description="Certificate: diagonal of the plant's friction matrix D (lambda_m{D}, lambda_M{D} are its extremes). Default: Table I" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="cert_D[3]" valueReference="57" description="Certificate: diagonal of the plant's friction matrix D (lambda_m{D}, lambda_M{D} are its extremes). Default: Table I" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="cert_k_g1" valueReference="58" description="Certificate: k_g1 = n max |dg_i/dq_j| (Property 2, eq. 7). Default: Table I over the whole torus" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" min="0" start="72.68540070062512"/>
    </ScalarVariable>
    <ScalarVariable name="cert_k_g2" valueReference="59" description="Certificate: k_g2 = n^2 max |d2g_i/dq_j dq_k| (Property 2, eq. 8). Default: Table I over the whole torus" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad2" min="0" start="531.6802490636978"/>
    </ScalarVariable>
    <ScalarVariable name="cert_dist_d1" valueReference="60" description="Certificate: bound ||d'||_1M = max_t sum_i |d_i'(t)| of the disturbance's first derivative, in (48). Default: the plant's default disturbance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/s" min="0" start="31.691373165856245"/>
    </ScalarVariable>
    <ScalarVariable name="cert_dist_d2" valueReference="61" description="Certificate: bound ||d''||_1M = max_t sum_i |d_i''(t)| of the disturbance's second derivative, in (49). Default: the plant's default disturbance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/s2" min="0" start="62.896987566115634"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="13" dependencies="1 4 7 10"/>
      <Unknown index="14" dependencies="2 5 8 11"/>
      <Unknown index="15" dependencies="3 6 9 12"/>
      <Unknown index="16" dependencies="1 7"/>
      <Unknown index="17" dependencies="2 8"/>
      <Unknown index="18" dependencies="3 9"/>
      <Unknown index="19" dependencies="1 4 7 10"/>
      <Unknown index="20" dependencies="2 5 8 11"/>
      <Unknown index="21" dependencies="3 6 9 12"/>
      <Unknown index="22" dependencies="1 4 7 10"/>
      <Unknown index="23" dependencies="2 5 8 11"/>
      <Unknown index="24" dependencies="3 6 9 12"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="13" dependencies="1 4 7 10 25 26 27 30 33 36 37 40 43 46 49"/>
      <Unknown index="14" dependencies="2 5 8 11 25 26 28 31 34 36 38 41 44 47 50"/>
      <Unknown index="15" dependencies="3 6 9 12 25 26 29 32 35 36 39 42 45 48 51"/>
      <Unknown index="16" dependencies="1 4 7 10 25 26 27 30 33 36 37 40 43 46 49"/>
      <Unknown index="17" dependencies="2 5 8 11 25 26 28 31 34 36 38 41 44 47 50"/>
      <Unknown index="18" dependencies="3 6 9 12 25 26 29 32 35 36 39 42 45 48 51"/>
      <Unknown index="19" dependencies="1 4 7 10 25 26 27 30 33 36 37 40 43 46 49"/>
      <Unknown index="20" dependencies="2 5 8 11 25 26 28 31 34 36 38 41 44 47 50"/>
      <Unknown index="21" dependencies="3 6 9 12 25 26 29 32 35 36 39 42 45 48 51"/>
      <Unknown index="22" dependencies="1 4 7 10 25 26 27 30 33 36 37 40 43 46 49"/>
      <Unknown index="23" dependencies="2 5 8 11 25 26 28 31 34 36 38 41 44 47 50"/>
      <Unknown index="24" dependencies="3 6 9 12 25 26 29 32 35 36 39 42 45 48 51"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
