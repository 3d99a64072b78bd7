<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="SingleTrack"
  guid="{c8e0db88-e41d-486f-9300-775e6caf3202}"
  description="Single track (bicycle) vehicle model after M. Gerdts: Pacejka or arctangent tyres, five-gear rear-wheel-drive powertrain, brakes, rolling and air resistance"
  author="The SingleTrack developers"
  version="0.1.0"
  copyright="Copyright 2026 The SingleTrack developers"
  license="MIT OR Apache-2.0"
  generationTool="SingleTrack xtask"
  variableNamingConvention="flat"
  numberOfEventIndicators="2">

  <ModelExchange
    modelIdentifier="SingleTrack"
    needsExecutionTool="false"
    completedIntegratorStepNotNeeded="true"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="true"/>

  <CoSimulation
    modelIdentifier="SingleTrack"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="true"/>

  <UnitDefinitions>
    <Unit name="1"><BaseUnit/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m2"><BaseUnit m="2"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/><DisplayUnit name="km/h" factor="3.6"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/><DisplayUnit name="deg/s" factor="57.29577951308232"/><DisplayUnit name="rpm" factor="9.549296585513721"/></Unit>
    <Unit name="rad/s2"><BaseUnit rad="1" s="-2"/><DisplayUnit name="deg/s2" factor="57.29577951308232"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="kg/m3"><BaseUnit kg="1" m="-3"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
  </UnitDefinitions>

  <TypeDefinitions>
    <SimpleType name="Acceleration"><Real quantity="Acceleration" unit="m/s2"/></SimpleType>
    <SimpleType name="Angle"><Real quantity="Angle" unit="rad" displayUnit="deg"/></SimpleType>
    <SimpleType name="AngularAcceleration"><Real quantity="AngularAcceleration" unit="rad/s2"/></SimpleType>
    <SimpleType name="AngularVelocity"><Real quantity="AngularVelocity" unit="rad/s"/></SimpleType>
    <SimpleType name="Area"><Real quantity="Area" unit="m2"/></SimpleType>
    <SimpleType name="Density"><Real quantity="Density" unit="kg/m3"/></SimpleType>
    <SimpleType name="Dimensionless"><Real unit="1"/></SimpleType>
    <SimpleType name="Force"><Real quantity="Force" unit="N"/></SimpleType>
    <SimpleType name="Length"><Real quantity="Length" unit="m"/></SimpleType>
    <SimpleType name="Mass"><Real quantity="Mass" unit="kg"/></SimpleType>
    <SimpleType name="MomentOfInertia"><Real quantity="MomentOfInertia" unit="kg.m2"/></SimpleType>
    <SimpleType name="Torque"><Real quantity="Torque" unit="N.m"/></SimpleType>
    <!-- The codes of the Integer parameter tyreModel (libcosim reads no Enumeration variable) -->
    <SimpleType name="TyreModel" description="The lateral tyre force law (docs/model.md, &quot;Lateral tyre forces&quot;); the codes of the parameter tyreModel, an Integer in FMI 2.0 and an Enumeration in FMI 3.0">
      <Enumeration>
        <Item name="AT" value="1" description="The arctangent law F_s = cAT1*arctan(cAT2*alpha)"/>
        <Item name="Pacejka" value="2" description="The magic formula of Pacejka"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="Velocity"><Real quantity="Velocity" unit="m/s"/></SimpleType>
  </TypeDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Lifecycle of the instance: instantiation, initialisation, reset, termination"/>
    <Category name="logStatusWarning" description="Calls that returned the status Warning (fmi2Warning, fmi3Warning), such as an input clamped to its range"/>
    <Category name="logStatusError" description="Calls that returned the status Error (fmi2Error, fmi3Error), with what was wrong and what would be right"/>
    <Category name="logAll" description="Every message, including solver statistics of each communication step"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="10" tolerance="1e-6" stepSize="0.001"/>

  <!-- What FMI 2.0 has no words for, read by the build and by the FMI 3.0 translation:
       the event indicators' variables, in the order of fmi2GetEventIndicators, and the
       Integers that hold an Enumeration type's codes. -->
  <VendorAnnotations>
    <Tool name="SingleTrack">
      <Variables>
        <EventIndicator variable="z_motion"/>
        <EventIndicator variable="z_heading"/>
        <Enumeration variable="tyreModel" declaredType="TyreModel"/>
      </Variables>
    </Tool>
  </VendorAnnotations>

  <ModelVariables>
    <!-- Driver and disturbance inputs: index 1 to 5 -->
    <ScalarVariable name="delta" valueReference="1" causality="input" variability="continuous" description="Steering angle of the front wheel, positive to the left">
      <Real declaredType="Angle" start="0" min="-0.5" max="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="F_B" valueReference="2" causality="input" variability="continuous" description="Total brake force, 2/3 on the front axle and 1/3 on the rear">
      <Real declaredType="Force" start="0" min="0" max="15000"/>
    </ScalarVariable>
    <ScalarVariable name="phi" valueReference="3" causality="input" variability="continuous" description="Accelerator pedal position">
      <Real declaredType="Dimensionless" start="0" min="0" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="v_wind" valueReference="4" causality="input" variability="continuous" description="Lateral air velocity v_R (side wind), positive from the left; at most hurricane-force gusts">
      <Real declaredType="Velocity" start="0" min="-100" max="100"/>
    </ScalarVariable>
    <ScalarVariable name="gear" valueReference="5" causality="input" variability="discrete" description="Selected gear mu">
      <Integer start="3" min="1" max="5"/>
    </ScalarVariable>

    <!-- States of equations of motion I, exposed as outputs: index 6 to 11 -->
    <ScalarVariable name="x" valueReference="10" causality="output" variability="continuous" initial="exact" description="Position of the centre of gravity in the inertial frame, x">
      <Real declaredType="Length" start="0" nominal="1"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="11" causality="output" variability="continuous" initial="exact" description="Position of the centre of gravity in the inertial frame, y (to the left of x)">
      <Real declaredType="Length" start="0" nominal="1"/>
    </ScalarVariable>
    <ScalarVariable name="v" valueReference="12" causality="output" variability="continuous" initial="exact" description="Speed of the centre of gravity">
      <Real declaredType="Velocity" start="20" min="0" nominal="10"/>
    </ScalarVariable>
    <ScalarVariable name="beta" valueReference="13" causality="output" variability="continuous" initial="exact" description="Side slip angle: the velocity points in direction psi - beta">
      <Real declaredType="Angle" start="0" nominal="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="psi" valueReference="14" causality="output" variability="continuous" initial="exact" description="Yaw angle, counter-clockwise, not wrapped">
      <Real declaredType="Angle" start="0" nominal="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="w_z" valueReference="15" causality="output" variability="continuous" initial="exact" description="Yaw rate, positive when turning left">
      <Real declaredType="AngularVelocity" start="0" nominal="0.1"/>
    </ScalarVariable>

    <!-- Derivatives of the states, for Model Exchange: index 12 to 17 -->
    <ScalarVariable name="der(x)" valueReference="40" causality="local" variability="continuous" initial="calculated" description="Velocity of the centre of gravity in the inertial frame, x: v*cos(psi - beta)">
      <Real declaredType="Velocity" derivative="6"/>
    </ScalarVariable>
    <ScalarVariable name="der(y)" valueReference="41" causality="local" variability="continuous" initial="calculated" description="Velocity of the centre of gravity in the inertial frame, y: v*sin(psi - beta)">
      <Real declaredType="Velocity" derivative="7"/>
    </ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="42" causality="local" variability="continuous" initial="calculated" description="Rate of change of the speed along the path (not the body-frame a_x)">
      <Real declaredType="Acceleration" derivative="8"/>
    </ScalarVariable>
    <ScalarVariable name="der(beta)" valueReference="43" causality="local" variability="continuous" initial="calculated" description="Rate of change of the side slip angle">
      <Real declaredType="AngularVelocity" derivative="9"/>
    </ScalarVariable>
    <ScalarVariable name="der(psi)" valueReference="44" causality="local" variability="continuous" initial="calculated" description="Rate of change of the yaw angle: the yaw rate w_z">
      <Real declaredType="AngularVelocity" derivative="10"/>
    </ScalarVariable>
    <ScalarVariable name="der(w_z)" valueReference="45" causality="local" variability="continuous" initial="calculated" description="Yaw acceleration">
      <Real declaredType="AngularAcceleration" derivative="11"/>
    </ScalarVariable>

    <!-- Computed outputs: index 18 to 28 -->
    <ScalarVariable name="a_x" valueReference="20" causality="output" variability="continuous" description="Longitudinal acceleration of the centre of gravity in the body frame">
      <Real declaredType="Acceleration"/>
    </ScalarVariable>
    <ScalarVariable name="a_y" valueReference="21" causality="output" variability="continuous" description="Lateral acceleration of the centre of gravity in the body frame, positive to the left">
      <Real declaredType="Acceleration"/>
    </ScalarVariable>
    <ScalarVariable name="alpha_f" valueReference="22" causality="output" variability="continuous" description="Slip angle of the front wheel">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="alpha_r" valueReference="23" causality="output" variability="continuous" description="Slip angle of the rear wheel">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="F_sf" valueReference="24" causality="output" variability="continuous" description="Lateral tyre force, front">
      <Real declaredType="Force"/>
    </ScalarVariable>
    <ScalarVariable name="F_sr" valueReference="25" causality="output" variability="continuous" description="Lateral tyre force, rear">
      <Real declaredType="Force"/>
    </ScalarVariable>
    <ScalarVariable name="F_lf" valueReference="26" causality="output" variability="continuous" description="Longitudinal tyre force, front: brake and rolling resistance">
      <Real declaredType="Force"/>
    </ScalarVariable>
    <ScalarVariable name="F_lr" valueReference="27" causality="output" variability="continuous" description="Longitudinal tyre force, rear: drive torque, brake and rolling resistance">
      <Real declaredType="Force"/>
    </ScalarVariable>
    <ScalarVariable name="w_mot" valueReference="28" causality="output" variability="continuous" description="Engine speed used for the torque, max(v*i_g*i_t/R, w_idle)">
      <Real declaredType="AngularVelocity" displayUnit="rpm"/>
    </ScalarVariable>
    <ScalarVariable name="M_mot" valueReference="29" causality="output" variability="continuous" description="Engine torque">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <ScalarVariable name="delta_w" valueReference="30" causality="output" variability="continuous" description="Steering wheel angle, i_L*delta">
      <Real declaredType="Angle"/>
    </ScalarVariable>

    <!-- Parameters: index 29 to 64 -->
    <ScalarVariable name="m" valueReference="100" causality="parameter" variability="fixed" description="Car mass">
      <Real declaredType="Mass" start="1239" min="1"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="101" causality="parameter" variability="fixed" description="Acceleration due to gravity">
      <Real declaredType="Acceleration" start="9.81" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="l_f" valueReference="102" causality="parameter" variability="fixed" description="Distance from the centre of gravity to the front axle">
      <Real declaredType="Length" start="1.19016" min="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="l_r" valueReference="103" causality="parameter" variability="fixed" description="Distance from the centre of gravity to the rear axle">
      <Real declaredType="Length" start="1.37484" min="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="e_SP" valueReference="104" causality="parameter" variability="fixed" description="Distance from the centre of gravity to the drag mount point">
      <Real declaredType="Length" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="R" valueReference="105" causality="parameter" variability="fixed" description="Wheel radius">
      <Real declaredType="Length" start="0.302" min="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="I_zz" valueReference="106" causality="parameter" variability="fixed" description="Yaw moment of inertia">
      <Real declaredType="MomentOfInertia" start="1752" min="1"/>
    </ScalarVariable>
    <ScalarVariable name="i_L" valueReference="107" causality="parameter" variability="fixed" description="Steering wheel transmission, delta_w = i_L*delta">
      <Real declaredType="Dimensionless" start="21.1"/>
    </ScalarVariable>
    <ScalarVariable name="c_w" valueReference="108" causality="parameter" variability="fixed" description="Air drag coefficient">
      <Real declaredType="Dimensionless" start="0.3" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="rho" valueReference="109" causality="parameter" variability="fixed" description="Air density">
      <Real declaredType="Density" start="1.249512" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="A" valueReference="110" causality="parameter" variability="fixed" description="Effective flow surface">
      <Real declaredType="Area" start="1.4378946874" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="c_y" valueReference="111" causality="parameter" variability="fixed" description="Lateral air drag coefficient">
      <Real declaredType="Dimensionless" start="0.3" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="i_g1" valueReference="112" causality="parameter" variability="fixed" description="Gear ratio, first gear">
      <Real declaredType="Dimensionless" start="3.91" min="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="i_g2" valueReference="113" causality="parameter" variability="fixed" description="Gear ratio, second gear">
      <Real declaredType="Dimensionless" start="2.002" min="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="i_g3" valueReference="114" causality="parameter" variability="fixed" description="Gear ratio, third gear">
      <Real declaredType="Dimensionless" start="1.33" min="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="i_g4" valueReference="115" causality="parameter" variability="fixed" description="Gear ratio, fourth gear">
      <Real declaredType="Dimensionless" start="1.0" min="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="i_g5" valueReference="116" causality="parameter" variability="fixed" description="Gear ratio, fifth gear">
      <Real declaredType="Dimensionless" start="0.805" min="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="i_t" valueReference="117" causality="parameter" variability="fixed" description="Motor torque transmission (final drive)">
      <Real declaredType="Dimensionless" start="3.91" min="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="B_f" valueReference="118" causality="parameter" variability="fixed" description="Pacejka stiffness factor, front">
      <Real declaredType="Dimensionless" start="10.96" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="C_f" valueReference="119" causality="parameter" variability="fixed" description="Pacejka shape factor, front">
      <Real declaredType="Dimensionless" start="1.3" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="D_f" valueReference="120" causality="parameter" variability="fixed" description="Pacejka peak value, front">
      <Real declaredType="Force" start="4560.4" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="E_f" valueReference="121" causality="parameter" variability="fixed" description="Pacejka curvature factor, front">
      <Real declaredType="Dimensionless" start="-0.5"/>
    </ScalarVariable>
    <ScalarVariable name="B_r" valueReference="122" causality="parameter" variability="fixed" description="Pacejka stiffness factor, rear">
      <Real declaredType="Dimensionless" start="12.67" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="C_r" valueReference="123" causality="parameter" variability="fixed" description="Pacejka shape factor, rear">
      <Real declaredType="Dimensionless" start="1.3" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="D_r" valueReference="124" causality="parameter" variability="fixed" description="Pacejka peak value, rear">
      <Real declaredType="Force" start="3947.81" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="E_r" valueReference="125" causality="parameter" variability="fixed" description="Pacejka curvature factor, rear">
      <Real declaredType="Dimensionless" start="-0.5"/>
    </ScalarVariable>
    <ScalarVariable name="cAT1_f" valueReference="126" causality="parameter" variability="fixed" description="Arctangent tyre model force scale, front">
      <Real declaredType="Force" start="2165.886" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="cAT2_f" valueReference="127" causality="parameter" variability="fixed" description="Arctangent tyre model slip scale, front">
      <Real declaredType="Dimensionless" start="30.0" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="cAT1_r" valueReference="128" causality="parameter" variability="fixed" description="Arctangent tyre model force scale, rear">
      <Real declaredType="Force" start="2167.479" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="cAT2_r" valueReference="129" causality="parameter" variability="fixed" description="Arctangent tyre model slip scale, rear">
      <Real declaredType="Dimensionless" start="30.0" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="f_R0" valueReference="130" causality="parameter" variability="fixed" description="Rolling resistance coefficient, constant term">
      <Real declaredType="Dimensionless" start="0.009" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="f_R1" valueReference="131" causality="parameter" variability="fixed" description="Rolling resistance coefficient, linear term in V/100 (V in km/h)">
      <Real declaredType="Dimensionless" start="0.002" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="f_R4" valueReference="132" causality="parameter" variability="fixed" description="Rolling resistance coefficient, quartic term in V/100 (V in km/h)">
      <Real declaredType="Dimensionless" start="0.0003" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="w_idle" valueReference="133" causality="parameter" variability="fixed" description="Idle engine speed: the torque is evaluated at max(w_mot, w_idle) (clutch slip)">
      <Real declaredType="AngularVelocity" displayUnit="rpm" start="83.7758" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="v_blend" valueReference="134" causality="parameter" variability="fixed" description="Speed below which the model blends into the kinematic single track model">
      <Real declaredType="Velocity" start="1.0" min="0.01"/>
    </ScalarVariable>
    <!-- An Integer, not an Enumeration: libcosim ignores FMI 2.0 Enumeration variables.
         VendorAnnotations makes it an Enumeration of TyreModel in FMI 3.0 and in the code. -->
    <ScalarVariable name="tyreModel" valueReference="200" causality="parameter" variability="fixed" description="Lateral tyre model: 1 = AT (arctangent), 2 = Pacejka (magic formula)">
      <Integer start="2" min="1" max="2"/>
    </ScalarVariable>

    <!-- Event indicators of Model Exchange: index 65 and 66. FMI 2.0 returns them through
         fmi2GetEventIndicators; VendorAnnotations makes them the EventIndicator variables of
         FMI 3.0's ModelStructure. -->
    <ScalarVariable name="z_motion" valueReference="50" causality="local" variability="continuous" initial="calculated" description="Event indicator of the mode: rolling, v + 1 s*max(a_rest, 0), which falls through 0 where the car comes to rest; stopped, the acceleration at rest a_rest, which rises through 0 where it pulls away">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="z_heading" valueReference="51" causality="local" variability="continuous" initial="calculated" description="Event indicator of the heading: cos(beta), positive while the car moves forwards along its axis, crossing 0 where a spinning car turns tail first or forwards again">
      <Real declaredType="Dimensionless"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="6" dependencies="6"/>
      <Unknown index="7" dependencies="7"/>
      <Unknown index="8" dependencies="8"/>
      <Unknown index="9" dependencies="9"/>
      <Unknown index="10" dependencies="10"/>
      <Unknown index="11" dependencies="11"/>
      <Unknown index="18" dependencies="1 2 3 4 5 8 9 11"/>
      <Unknown index="19" dependencies="1 2 3 4 5 8 9 11"/>
      <Unknown index="20" dependencies="1 8 9 11"/>
      <Unknown index="21" dependencies="8 9 11"/>
      <Unknown index="22" dependencies="1 8 9 11"/>
      <Unknown index="23" dependencies="8 9 11"/>
      <Unknown index="24" dependencies="2 8"/>
      <Unknown index="25" dependencies="2 3 5 8"/>
      <Unknown index="26" dependencies="5 8"/>
      <Unknown index="27" dependencies="3 5 8"/>
      <Unknown index="28" dependencies="1"/>
    </Outputs>
    <Derivatives>
      <Unknown index="12" dependencies="8 9 10"/>
      <Unknown index="13" dependencies="8 9 10"/>
      <Unknown index="14" dependencies="1 2 3 4 5 8 9 11"/>
      <Unknown index="15" dependencies="1 2 3 4 5 8 9 11"/>
      <Unknown index="16" dependencies="11"/>
      <Unknown index="17" dependencies="1 2 3 4 5 8 9 11"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="12" dependencies="8 9 10"/>
      <Unknown index="13" dependencies="8 9 10"/>
      <Unknown index="14" dependencies="1 2 3 4 5 8 9 11 29 30 31 32 34 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64"/>
      <Unknown index="15" dependencies="1 2 3 4 5 8 9 11 29 30 31 32 34 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64"/>
      <Unknown index="16" dependencies="11"/>
      <Unknown index="17" dependencies="1 2 3 4 5 8 9 11 29 30 31 32 33 34 35 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64"/>
      <Unknown index="18" dependencies="1 2 3 4 5 8 9 11 29 30 31 32 34 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64"/>
      <Unknown index="19" dependencies="1 2 3 4 5 8 9 11 29 30 31 32 34 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64"/>
      <Unknown index="20" dependencies="1 8 9 11 31"/>
      <Unknown index="21" dependencies="8 9 11 32"/>
      <Unknown index="22" dependencies="1 8 9 11 31 47 48 49 50 55 56 63 64"/>
      <Unknown index="23" dependencies="8 9 11 32 51 52 53 54 57 58 63 64"/>
      <Unknown index="24" dependencies="2 8 9 29 30 31 32 59 60 61"/>
      <Unknown index="25" dependencies="2 3 5 8 9 29 30 31 32 34 41 42 43 44 45 46 59 60 61 62"/>
      <Unknown index="26" dependencies="5 8 34 41 42 43 44 45 46 62"/>
      <Unknown index="27" dependencies="3 5 8 34 41 42 43 44 45 46 62"/>
      <Unknown index="28" dependencies="1 36"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
