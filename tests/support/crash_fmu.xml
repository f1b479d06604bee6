<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="crash" guid="{5d1c0c6e-crash-fmu-0001}"
    variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Crash" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="crash_time" valueReference="1" causality="parameter" variability="fixed">
      <Real start="1e300"/>
    </ScalarVariable>
    <ScalarVariable name="crash_mode" valueReference="0" causality="parameter" variability="fixed"
        description="0: never, 1: segfault, 2: abort(), 3: exit(0), in the fmi2DoStep from crash_time on; 4: segfault in the fmi2GetReal of x once x &gt;= crash_time">
      <Integer start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
