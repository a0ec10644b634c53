  # Seed 002's bank (figure 11) after the engine of engine.inc: three TS estimators, their
  # filters, the thresholds and the signatures (diesel_bank.cfg explains each). The models and
  # thresholds come from the folder of the config that includes this file (r1.ts .. r3.ts,
  # thresholds.inc): configs/diesel/ for the TVA loop closed, configs/diesel/open_loop/ for open.
  { name = "r1"; type = "ts"; mode = "simulation"; min_activation = 0.0;
@include "r1.ts"
  },
  { name = "r2"; type = "ts"; mode = "simulation"; min_activation = 0.0;
@include "r2.ts"
  },
  { name = "r3"; type = "ts"; mode = "simulation"; min_activation = 0.0;
@include "r3.ts"
  },
  { name = "f1"; type = "moving_average"; window = 300; },
  { name = "f2"; type = "moving_average"; window = 300; },
  { name = "f3"; type = "moving_average"; window = 300; },
  { name = "detect"; type = "threshold"; width = 3; method = "statistical"; delta = 4.6;
    learn = 0; n_on = 20; n_off = 600; clear_ratio = 0.5; uncertain = "hold";
@include "thresholds.inc"
  },
  { name = "isolate"; type = "signature"; symptoms = 3; faults = 3; confirm = 120.0;
    matrix = [ 1.0, 0.0, 0.0,
              -1.0, 1.0, 0.0,
               1.0, 0.0, 1.0 ]; }
