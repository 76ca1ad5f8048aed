<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="NativePantograph" guid="{8c4e810f-3df3-4a00-8276-176fa3c9f000}"
  description="2-mass pantograph in penalty contact, native C, wire height in mm" generationTool="hand-written"
  variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="NativePantograph" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUstate="true"
    canSerializeFMUstate="false" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="mm"><BaseUnit m="1" factor="0.001"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Integrator">
      <Enumeration>
        <Item name="rk4" value="1" description="classical Runge-Kutta"/>
        <Item name="heun" value="2" description="Heun's method"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="z_wire" valueReference="0" causality="input" variability="continuous" description="wire height">
      <Real unit="mm" start="5300"/></ScalarVariable>
    <ScalarVariable name="F_contact" valueReference="1" causality="output" variability="continuous" initial="calculated"
      description="contact force, pushing the pantograph down"><Real unit="N"/></ScalarVariable>
    <ScalarVariable name="m1" valueReference="2" causality="parameter" variability="fixed"><Real unit="kg" start="7.2"/></ScalarVariable>
    <ScalarVariable name="m2" valueReference="3" causality="parameter" variability="fixed"><Real unit="kg" start="15"/></ScalarVariable>
    <ScalarVariable name="c1" valueReference="4" causality="parameter" variability="fixed"><Real unit="N.s/m" start="10"/></ScalarVariable>
    <ScalarVariable name="c2" valueReference="5" causality="parameter" variability="fixed"><Real unit="N.s/m" start="90"/></ScalarVariable>
    <ScalarVariable name="k1" valueReference="6" causality="parameter" variability="fixed"><Real unit="N/m" start="4200"/></ScalarVariable>
    <ScalarVariable name="k2" valueReference="7" causality="parameter" variability="fixed"><Real unit="N/m" start="50"/></ScalarVariable>
    <ScalarVariable name="k_h" valueReference="8" causality="parameter" variability="fixed"><Real unit="N/m" start="50000"/></ScalarVariable>
    <ScalarVariable name="F_static" valueReference="9" causality="parameter" variability="fixed"><Real unit="N" start="120"/></ScalarVariable>
    <ScalarVariable name="substeps" valueReference="0" causality="parameter" variability="fixed"><Integer start="10"/></ScalarVariable>
    <ScalarVariable name="integrator" valueReference="1" causality="parameter" variability="fixed">
      <Enumeration declaredType="Integrator" start="1"/></ScalarVariable>
    <ScalarVariable name="clip" valueReference="0" causality="parameter" variability="fixed" description="contact can be lost">
      <Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="label" valueReference="0" causality="parameter" variability="fixed"><String start="native"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2" dependencies="1" dependenciesKind="dependent"/></Outputs>
    <InitialUnknowns><Unknown index="2" dependencies="1 10" dependenciesKind="dependent dependent"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
