<?xml version="1.0" encoding="UTF-8"?>
<!-- Hand-written test file in the style of Dymola / OpenModelica exports: namespaces,
     xsi attributes, comments, processing instructions, vendor annotations, aliases. -->
<?tool-specific instruction="ignored"?>
<fmiModelDescription
  xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
  xsi:noNamespaceSchemaLocation="fmi2ModelDescription.xsd"
  guid="{a1b2c3d4-0000-4000-8000-123456789abc}"
  modelName="Heater.Controlled"
  fmiVersion="2.0"
  generationTool="Dymola Version 2023x, 2022-10-07"
  generationDateAndTime="2024-01-01T12:00:00Z"
  variableNamingConvention="structured"
  numberOfEventIndicators="2"
  description="Room &amp; heater &lt;test&gt;"
  author="Jane &quot;JD&quot; Doe"
  version="1.2"
  copyright="(c) 2024"
  license="BSD-2-Clause">
  <ModelExchange modelIdentifier="Heater_Controlled" completedIntegratorStepNotNeeded="true"
      canGetAndSetFMUstate="true" providesDirectionalDerivative="true">
    <SourceFiles>
      <File name="all.c"/>
    </SourceFiles>
  </ModelExchange>
  <CoSimulation
    providesDirectionalDerivative="true"
    modelIdentifier="Heater_Controlled"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="true"
    maxOutputDerivativeOrder="1"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="1"
    canNotUseMemoryManagementFunctions="false"/>
  <UnitDefinitions>
    <Unit name="K">
      <BaseUnit K="1"/>
      <DisplayUnit name="degC" offset="-273.15"/>
    </Unit>
    <Unit name="W">
      <BaseUnit kg="1" m="2" s="-3"/>
      <DisplayUnit name="kW" factor="0.001"/>
    </Unit>
    <Unit name="K/s">
      <BaseUnit K="1" s="-1"/>
    </Unit>
    <Unit name="rpm">
      <BaseUnit rad="1" s="-1" factor="0.10471975511965977"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Modelica.SIunits.Temperature">
      <Real quantity="ThermodynamicTemperature" unit="K" displayUnit="degC" min="0.0" nominal="300"/>
    </SimpleType>
    <SimpleType name="Modes" description="operating mode">
      <Enumeration>
        <Item name="off" value="1" description="switched off"/>
        <Item name="on" value="2"/>
        <Item name="auto" value="3"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="Count">
      <Integer min="0" max="100"/>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logStatusError"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="3600.0" tolerance="1E-06" stepSize="0.5"/>
  <VendorAnnotations>
    <Tool name="Dymola">
      <Settings><![CDATA[ x < y & z ]]></Settings>
    </Tool>
  </VendorAnnotations>
  <ModelVariables>
    <!-- Index = 1 -->
    <ScalarVariable name="T_set" valueReference="16777216" causality="parameter" variability="tunable" description="set point">
      <Real declaredType="Modelica.SIunits.Temperature" start="293.15"/>
      <Annotations>
        <Tool name="Dymola"><Dialog group="Parameters"/></Tool>
      </Annotations>
    </ScalarVariable>
    <!-- Index = 2 -->
    <ScalarVariable name="room.T" valueReference="33554432" causality="output" initial="exact">
      <Real declaredType="Modelica.SIunits.Temperature" start="288.15"/>
    </ScalarVariable>
    <!-- Index = 3: alias of room.T -->
    <ScalarVariable name="sensor.T" valueReference="33554432" causality="local" initial="calculated">
      <Real declaredType="Modelica.SIunits.Temperature"/>
    </ScalarVariable>
    <!-- Index = 4 -->
    <ScalarVariable name="der(room.T)" valueReference="587202560" causality="local" initial="calculated">
      <Real unit="K/s" derivative="2"/>
    </ScalarVariable>
    <!-- Index = 5 -->
    <ScalarVariable name="Q_flow" valueReference="352321536" causality="input">
      <Real unit="W" displayUnit="kW" start="0" min="-1e4" max="1e4"/>
    </ScalarVariable>
    <!-- Index = 6 -->
    <ScalarVariable name="mode" valueReference="100663296" causality="parameter" variability="fixed">
      <Enumeration declaredType="Modes" start="3"/>
    </ScalarVariable>
    <!-- Index = 7 -->
    <ScalarVariable name="switches" valueReference="100663297" causality="output" variability="discrete">
      <Integer declaredType="Count"/>
    </ScalarVariable>
    <!-- Index = 8 -->
    <ScalarVariable name="heating" valueReference="100663298" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <!-- Index = 9 -->
    <ScalarVariable name="label" valueReference="0" causality="parameter" variability="fixed">
      <String start="room 1"/>
    </ScalarVariable>
    <!-- Index = 10 -->
    <ScalarVariable name="time" valueReference="1" causality="independent" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- Index = 11 -->
    <ScalarVariable name="speed" valueReference="2" causality="calculatedParameter" variability="fixed">
      <Real unit="rpm"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="2" dependenciesKind="dependent"/>
      <Unknown index="7" dependencies="2 5" dependenciesKind="dependent discrete"/>
      <Unknown index="8"/>
    </Outputs>
    <Derivatives>
      <Unknown index="4" dependencies="2 5" dependenciesKind="dependent dependent"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="4" dependencies="1 2 5"/>
      <Unknown index="7" dependencies="2 5"/>
      <Unknown index="8"/>
      <Unknown index="11" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
