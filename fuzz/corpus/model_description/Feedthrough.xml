<?xml version="1.0" encoding="ISO-8859-1"?>
<fmiModelDescription fmiVersion="2.0" modelName="Feedthrough" guid="{8c4e810f-3df3-4a00-8276-176fa3c9f004}" numberOfEventIndicators="0">

  <ModelExchange modelIdentifier="Feedthrough">
    <SourceFiles>
      <File name="fmi2.c"/>
      <File name="euler.c"/>
      <File name="model.c"/>
      <File name="slave.c"/>
    </SourceFiles>
  </ModelExchange>

  <CoSimulation modelIdentifier="Feedthrough" canHandleVariableCommunicationStepSize="true">
    <SourceFiles>
      <File name="fmi2.c"/>
      <File name="euler.c"/>
      <File name="model.c"/>
      <File name="slave.c"/>
    </SourceFiles>
  </CoSimulation>

  <LogCategories>
    <Category name="logAll"/>
    <Category name="logError"/>
    <Category name="logFmiCall"/>
    <Category name="logEvent"/>
  </LogCategories>

  <DefaultExperiment stopTime="2"/>

  <ModelVariables>
    <ScalarVariable name="real_fixed_param" valueReference="0" causality="parameter" variability="fixed">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="real_tunable_param" valueReference="1" causality="parameter" variability="tunable">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="real_continuous_in" valueReference="2" description="" causality="input">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="real_continuous_out" valueReference="3" description="" causality="output" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="real_discrete_in" valueReference="4" description="" causality="input" variability="discrete">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="real_discrete_out" valueReference="5" description="" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="int_in" valueReference="6" description="" causality="input" variability="discrete">
      <Integer start="0"/>
    </ScalarVariable>
    <ScalarVariable name="int_out" valueReference="7" description="" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="bool_in" valueReference="8" description="boolean input" causality="input" variability="discrete">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="bool_out" valueReference="9" description="boolean output" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="string_in" valueReference="10" description="string input" causality="parameter" variability="fixed">
      <String start="QTronic"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies="1" dependenciesKind="constant"/>
      <Unknown index="6" dependencies="5" dependenciesKind="constant"/>
      <Unknown index="8" dependencies="7" dependenciesKind="constant"/>
      <Unknown index="10" dependencies="9" dependenciesKind="constant"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4" dependencies="1 2 3" dependenciesKind="constant constant constant"/>
      <Unknown index="6" dependencies="5" dependenciesKind="constant"/>
      <Unknown index="8" dependencies="7" dependenciesKind="constant"/>
      <Unknown index="10" dependencies="9" dependenciesKind="constant"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
