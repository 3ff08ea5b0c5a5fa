# A heavy carry from a cart to a staging table: the worker's hand passes points of the straight
# path that one IK run from the rest pose misses. Every point must be solved and held.

import "worker"

pose cart    = (0.85, 0.80, 0.00)
pose staging = (0.70, 0.62, 0.05)

part MT "servo motor" { mass 6.2 kg }

agent operator : worker { base (1.10, 0.40, -0.75) yaw 180 deg }

assembly done {
  feed MT: pickup MT at cart, transport MT for 12 s, place MT at staging

  join MT -> done {
    task check: hold MT at staging for 5 s
  }
}
