# Accumulated fatigue with a wait: the worker holds a bracket, waits while the cobot drills, then
# aligns the cover with the same (right) hand. The plan's V for the alignment must include the
# 10 s of recovery between the two (eq. 4), not take the tasks back to back.

import "panda"
import "worker"

pose bench = (0.55, 0.00, 0.10)
pose side  = (0.55, 0.15, 0.15)

part A "bracket" { mass 1.5 kg }
part B "cover"   { mass 300 g }

agent cobot : panda {
  base (0, 0, 0)
  skills drill
}

agent operator : worker {
  base (1.10, 0, -0.75) yaw 180 deg
  tcp right_hand
  skills hold, align
}

assembly done {
  # A and B are already on the bench.
  join A, B -> done {
    task hold_a:  hold A at bench for 20 s
    task drill_b: drill B at side for 10 s force 20 N
    task align_b: align B with A at side for 15 s
  }
}

settings {
  fatigue accumulated
}
