# A pose with an orientation: the plate is put down at `b` turned 90 deg about z and tilted 0.1 rad.
# Every configuration in the plan must hold that orientation; an agent that cannot is infinite,
# with the reason.

import "panda"
import "worker"

pose bench = (0.55, 0.00, 0.10)
pose b     = (0.50, 0.10, 0.20) rpy (0.1 rad, 0, 90 deg)

part P "plate" { mass 500 g }

agent cobot : panda  { base (0, 0, 0) }
agent w1    : worker { base (1.10, 0, -0.75) yaw 180 deg }

agent w2 : worker {
  base (0.55, 0.75, -0.75) yaw -90 deg
  body height 1.55 m, mass 55 kg
}

assembly done {
  feed P: pickup P at bench, transport P for 10 s, place P at b

  join P -> done {
    task hold_p: hold P at b for 20 s
  }
}
