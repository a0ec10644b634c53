# Seed 001's two fuzzy output estimators (eq. 1), identified by scripts/identify-vehicle.sh:
#   gamma_t(k) = f1{alpha_V(k-4); gamma_t(k-1), gamma_t(k-4)}
#   psi'(k)    = f2{alpha_V(k-2), alpha_V(k-3), alpha_V(k-4); psi'(k-1), psi'(k-2)}
# Both run as observers (gamma 0) and switch to gamma_f = 0.85 once their normalised residual
# leaves [-1, 1], so that they do not learn the oversteer.
  { name = "ay_obs"; type = "frm"; mode = "switched"; gamma_f = 0.85; persist = 3;
@include "ay.frm"
  },
  { name = "yaw_obs"; type = "frm"; mode = "switched"; gamma_f = 0.85; persist = 3;
@include "yaw.frm"
  },
  # The two observers' flags combined: oversteer is diagnosed when both flag (either alone is
  # a warning, FLAG), latched until the operator resets it; the alarm board annunciates it.
  # docs/results-vehicle.md: on 1000 nominal laps this removes the false alarms either observer
  # alone raises, at the lateral-acceleration observer's delay.
  { name = "oversteer"; type = "diagnosis"; n = 2; weights = [1.0, 1.0]; need = 2.0;
    policy = "latched"; },
  { name = "board"; type = "alarm"; names = ["oversteer"]; priority = 1; }
