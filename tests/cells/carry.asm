# A gearbox housing picked up from a tray at the worker's right and put down in front of them:
# it stays in the hand that picked it up.

import "worker"

pose right_tray = (0.75, 0.50, 0.05)
pose bench      = (0.60, 0.00, 0.10)

part H "gearbox housing" { mass 2.5 kg }

agent operator : worker { base (1.10, 0, -0.75) yaw 180 deg }

assembly done {
  feed H: pickup H at right_tray, transport H for 8 s, place H at bench

  join H -> done {
    task check: hold H at bench for 5 s
  }
}
