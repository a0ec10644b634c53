  # The incipient-fault test on the bank's three raw residuals (the `glr` block,
  # docs/blocks/glr.md): a fault that grows from an unknown onset at an unknown rate, each case
  # along its own direction of r1 r2 r3 and with its own regressor, the model of its signature:
  #   case 1 compressor fouling: y falls by a fraction of itself, in every residual alike:
  #          direction 1 1 1, regressor r1.YHAT (the flow the fouling takes a share of)
  #   case 2 oil thermocouple:   u4 reads a fraction high; only r2 reads u4: direction 0 1 0,
  #          regressor the sensitivity of r2's estimate to that fraction (s2 below)
  #   case 3 sluggish TVA:       the loop's command u6 carries tau du6/dt more; only r3 reads u6:
  #          direction 0 0 1, regressor the sensitivity of r3's estimate to that (s3 below)
  # Each sensitivity is the estimator itself run a second time on the perturbed input, the
  # difference of the two estimates over the perturbation (a forward finite difference of the
  # parallel model, memberships included): the fault's signature per unit of the fault.
  { name = "u4_up"; type = "gain"; k = 1.01; },            # u4 one per cent high
  { name = "r2_u4"; type = "ts"; mode = "simulation"; min_activation = 0.0;
@include "r2.ts"
  },
  { name = "s2"; type = "sum"; signs = [100.0, -100.0]; },  # d yhat2 / d (relative u4 error)
  # tau0 s / (Tf s + 1) u6 = lead_lag(T1 = tau0 + Tf, T2 = Tf) - u6, tau0 = 0.2 s the actuator's
  # time constant, Tf = 0.3 s against the command's noise; u6 + 0.1 of it is the command of an
  # actuator 10 % slower
  { name = "u6_lead"; type = "lead_lag"; K = 1.0; T1 = 0.5; T2 = 0.3; },
  { name = "u6_slow"; type = "sum"; signs = [0.9, 0.1]; },
  { name = "r3_u6"; type = "ts"; mode = "simulation"; min_activation = 0.0;
@include "r3.ts"
  },
  { name = "s3"; type = "sum"; signs = [10.0, -10.0]; },    # d yhat3 / d (relative tau error)
  { name = "glr"; type = "glr"; width = 3; faults = 3;
    directions = [ 1.0, 0.0, 0.0,
                   1.0, 1.0, 0.0,
                   1.0, 0.0, 1.0 ];
    window = 1400.0; spacing = 10.0; settle = 100.0; confirm = 120.0;
@include "glr.inc"
  }
