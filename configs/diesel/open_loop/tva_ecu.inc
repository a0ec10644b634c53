  # The TVA open loop: tva_ecu in MAN, its output the drive profile's requested position (the
  # MAN_OUT input), so the TVA command u6 is the request itself and a sluggish actuator shows in
  # the air flow y only. configs/diesel/tva_ecu.inc closes the loop.
  { name = "tva_ecu"; type = "pid"; mode = "man"; K = 1.5; Ti = 0.2; out_min = 0.0;
    out_max = 100.0; out0 = 60.0; },
