  "y.OUT -> r1.Y", "u1.OUT -> r1.U[0]", "u2.OUT -> r1.U[1]", "u3.OUT -> r1.U[2]",
  "u5.OUT -> r1.U[3]",
  "y.OUT -> r2.Y", "u1.OUT -> r2.U[0]", "u2.OUT -> r2.U[1]", "u3.OUT -> r2.U[2]",
  "u4.OUT -> r2.U[3]", "u5.OUT -> r2.U[4]",
  "y.OUT -> r3.Y", "u1.OUT -> r3.U[0]", "u2.OUT -> r3.U[1]", "u3.OUT -> r3.U[2]",
  "u5.OUT -> r3.U[3]", "u6.OUT -> r3.U[4]",
  "r1.R -> f1.IN", "r2.R -> f2.IN", "r3.R -> f3.IN",
  "f1.OUT -> detect.R[0]", "f2.OUT -> detect.R[1]", "f3.OUT -> detect.R[2]",
  "detect.SYMPTOM -> isolate.S"
