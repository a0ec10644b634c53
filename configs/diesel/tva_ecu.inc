  # The ECU's position loop on the throttle valve actuator (TVA): the drive profile's TVA column is
  # the position the ECU asks for, and a PI drives the electric actuator (u6, the TVA command)
  # from the measured position, so that a sluggish actuator shows in the command, as seed 002's
  # table 1 has it. K and Ti: the actuator's lag (0.2 s) cancelled, a closed loop of about 0.13 s.
  # configs/diesel/open_loop/tva_ecu.inc is the same block in MAN: the command is the request.
  { name = "tva_ecu"; type = "pid"; mode = "auto"; K = 1.5; Ti = 0.2; out_min = 0.0;
    out_max = 100.0; out0 = 60.0; },
