# A crate carried and held with both hands: the load is shared between the arms.

import "panda"
import "worker"

pose shelf = (0.55, 0.25, 0.10)
pose bench = (0.55, 0.00, 0.10)

part BOX "crate" { mass 4 kg }

agent cobot    : panda  { base (0, 0, 0) }
agent operator : worker { base (1.10, 0, -0.75) yaw 180 deg }

assembly done {
  feed BOX: pickup BOX at shelf both hands, transport BOX for 10 s, place BOX at bench

  join BOX -> done {
    task hold_box: hold BOX at bench for 30 s both hands
  }
}

settings {
  effort body   # the worker's own weight counts too
}
