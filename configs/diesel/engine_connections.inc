  "cycle.OUT[0] -> eng.N", "cycle.OUT[1] -> eng.FUEL", "cycle.OUT[2] -> eng.EGR",
  "cycle.OUT[3] -> tva_ecu.SP", "cycle.OUT[3] -> tva_ecu.MAN_OUT", "eng.TVA_POS -> tva_ecu.PV",
  "tva_ecu.OUT -> eng.TVA", "ambient.OUT -> eng.T_AMB",
  "one.OUT -> fouling.IN", "fouling.OUT -> eng.COMP_FLOW",
  "one.OUT -> tva_wear.IN", "tva_wear.OUT -> eng.TVA_LAG",
  "eng.T_OIL -> oil_decal.IN",
  "cycle.OUT[1] -> u1.IN", "cycle.OUT[0] -> u2.IN", "ambient.OUT -> u3.IN",
  "oil_decal.OUT -> u4.IN", "cycle.OUT[2] -> u5.IN", "tva_ecu.OUT -> u6.IN",
  "eng.W_AIR -> y.IN"
