# The engine of seed 002's bench, shared by the recording and the bank diagrams: a drive profile
# of working points (speed, fuelling, EGR and TVA commands, as an ECU schedules them) visited at
# random with a step dither, the ambient temperature drifting slowly, the mean-value air path,
# the three incipient faults of section 3.1 (all healthy unless a rate is set), and measurement
# noise per table 4 on every signal the estimators see.
  { name = "cycle"; type = "source.profile"; columns = 4; order = "random";
    hold = 40.0; hold_spread = 0.5; ramp = 4.0;
    #          speed  fuel  EGR   TVA      rpm, mg/stroke, %, %
    points = [  800.0,  8.0, 50.0, 60.0,
               1200.0, 14.0, 45.0, 70.0,
               1500.0, 20.0, 40.0, 75.0,
               1800.0, 16.0, 45.0, 65.0,
               2000.0, 28.0, 30.0, 85.0,
               2200.0, 36.0, 20.0, 90.0,
               2500.0, 30.0, 25.0, 80.0,
               2800.0, 42.0, 12.0, 90.0,
               3200.0, 48.0,  8.0, 95.0 ];
    dither = [60.0, 2.0, 6.0, 3.0]; dither_period = 1.5;
    lo = [700.0, 4.0, 0.0, 20.0]; hi = [4000.0, 60.0, 100.0, 100.0]; },
  { name = "ambient"; type = "source.sine"; amplitude = 3.0; frequency = 0.0011; offset = 20.0; },
  { name = "one"; type = "constant"; value = 1.0; },
  # fault case 1: compressor fouling, the flow for a given pressure ratio falls by `rate` %/h
  { name = "fouling"; type = "fault.ramp_rel"; rate = 0.0; t_start = 850.0; },
  # fault case 3: the TVA slows down, its time constant grows by `rate` %/h
  { name = "tva_wear"; type = "fault.ramp_rel"; rate = 0.0; t_start = 850.0; },
  # The ECU's position loop on the throttle valve actuator, `tva_ecu` (a pid block), from
  # tva_ecu.inc in the folder of the config that includes this file: configs/diesel/ closes the
  # loop (the paper's engine), configs/diesel/open_loop/ runs the TVA open loop.
@include "tva_ecu.inc"
  # a warm engine (oil at 90 degC), as diagnosis monitors are enabled only when warm
  { name = "eng"; type = "plant.diesel_air"; n0 = 800.0; fuel0 = 8.0; egr0 = 50.0; tva0 = 60.0;
    T_oil0 = 90.0;
    rtol = 1e-6; atol = 1e-8; },
  # fault case 2: the oil thermocouple decalibrates by `rate` %/h of its reading
  { name = "oil_decal"; type = "fault.ramp_rel"; rate = 0.0; t_start = 850.0; },
  # Measurement noise, table 4: sigma = accuracy x the signal's standard deviation over the
  # profile (fault-free, the pooled standard deviation of drive cycles 21..25, 2150 s each).
  { name = "u1"; type = "fault.noise"; sigma = 0.889; },    # fuelling 7 % of 12.70 mg
  { name = "u2"; type = "fault.noise"; sigma = 28.75; },    # speed 4 % of 718.8 rpm
  { name = "u3"; type = "fault.noise"; sigma = 0.0426; },   # intake air temperature 2 % of 2.13 degC
  { name = "u4"; type = "fault.noise"; sigma = 0.0408; },   # oil temperature 2 % of 2.04 degC
  { name = "u5"; type = "fault.noise"; sigma = 0.888; },    # EGR command 6 % of 14.81 %
  { name = "u6"; type = "fault.noise"; sigma = 0.460; },    # TVA command 4 % of 11.51 %
  { name = "y";  type = "fault.noise"; sigma = 1.956; }     # fresh-air flow 4 % of 48.90 g/s
