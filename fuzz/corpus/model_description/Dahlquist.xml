<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Dahlquist"
  guid="{60f98c50-9ada-5fab-9ccc-2bd3b3013bfd}"
  description="Dahlquist's test equation dx/dt = -k x, x(0) = x0; exact solution x0 exp(-k t)"
  author="rise-fmu developers"
  version="0.1.0"
  license="MIT OR Apache-2.0"
  generationTool="rise-fmu fmi-export 0.1.0"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Dahlquist" canHandleVariableCommunicationStepSize="true" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <UnitDefinitions>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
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
  <DefaultExperiment startTime="0" stopTime="10" tolerance="1e-10" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="k" valueReference="0" description="Decay rate k &gt; 0" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="x0" valueReference="1" description="Initial value x(0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="x" valueReference="2" description="The solution x(t)" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="2"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
