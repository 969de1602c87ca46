<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="integrator" guid="{8c4e810f-3df3-4a00-8276-176fa3c9f000}"
  description="y' = k u" generationTool="trrex tests" variableNamingConvention="flat" vendor:extra="ignored"
  xmlns:vendor="urn:example">
  <CoSimulation modelIdentifier="integrator" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canNotUseMemoryManagementFunctions="true" someVendorFlag="1"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Angle"><Real quantity="Angle" unit="rad" displayUnit="deg"/></SimpleType>
  </TypeDefinitions>
  <LogCategories><Category name="logAll" description="everything"/></LogCategories>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.1"/>
  <VendorAnnotations><Tool name="x"><Anything/></Tool></VendorAnnotations>
  <ModelVariables>
    <ScalarVariable name="k" valueReference="0" causality="parameter" variability="tunable"><Real start="1" min="-100" max="100"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="1" causality="input" description="rate input"><Real start="0" unit="m"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="2" causality="output" initial="exact"><Real start="0" unit="m"/><Annotations><Tool name="t"/></Annotations></ScalarVariable>
    <ScalarVariable name="max_step" valueReference="3" causality="parameter" variability="tunable"><Real start="1e9"/></ScalarVariable>
    <ScalarVariable name="stop_at" valueReference="4" causality="parameter" variability="tunable"><Real start="1e9"/></ScalarVariable>
    <ScalarVariable name="steps" valueReference="0" causality="output" variability="discrete"><Integer/></ScalarVariable>
    <ScalarVariable name="positive" valueReference="0" causality="output" variability="discrete"><Boolean/></ScalarVariable>
    <ScalarVariable name="label" valueReference="0" causality="parameter" variability="fixed"><String start="none"/></ScalarVariable>
    <ScalarVariable name="angle" valueReference="5" causality="local" variability="continuous"><Real declaredType="Angle"/></ScalarVariable>
    <ScalarVariable name="get_calls" valueReference="1" causality="local" variability="discrete"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="3" dependencies=""/><Unknown index="6"/><Unknown index="7"/></Outputs>
    <InitialUnknowns><Unknown index="6"/><Unknown index="7"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
