<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="{fmi_version}" modelName="Fake" guid="{guid}"
    variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{identifier}" canHandleVariableCommunicationStepSize="true"
      canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <LogCategories>
    <Category name="logAll"/>
  </LogCategories>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="k" valueReference="1" causality="parameter" variability="fixed">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="fatal_trigger" valueReference="2" causality="parameter" variability="tunable">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="n" valueReference="0" causality="output" variability="discrete" initial="exact">
      <Integer start="0"/>
    </ScalarVariable>
    <ScalarVariable name="flag" valueReference="0" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="label" valueReference="0" causality="parameter" variability="fixed">
      <String start=""/>
    </ScalarVariable>
    <ScalarVariable name="end_time" valueReference="3" causality="parameter" variability="fixed"
        description="The step that reaches this time ends the simulation as end_mode says">
      <Real start="1e300"/>
    </ScalarVariable>
    <ScalarVariable name="end_mode" valueReference="1" causality="parameter" variability="fixed"
        description="0: fmi2Discard with fmi2Terminated (the FMU ends the run), 1: plain fmi2Discard, 2: fmi2Pending">
      <Integer start="0"/>
    </ScalarVariable>
    <ScalarVariable name="note" valueReference="1" causality="output" variability="discrete" initial="calculated">
      <String/>
    </ScalarVariable>
    <ScalarVariable name="crash_time" valueReference="4" causality="parameter" variability="fixed"
        description="The first fmi2DoStep from t &gt;= crash_time crashes as crash_mode says">
      <Real start="1e300"/>
    </ScalarVariable>
    <ScalarVariable name="crash_mode" valueReference="2" causality="parameter" variability="fixed"
        description="0: never, 1: segmentation fault, 2: abort(), 3: exit(0), 4: exit(3)">
      <Integer start="0"/>
    </ScalarVariable>
    <ScalarVariable name="step_sleep" valueReference="5" causality="parameter" variability="fixed"
        description="Seconds each step sleeps (to make a run long)">
      <Real start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="9" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="9" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
