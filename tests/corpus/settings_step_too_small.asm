
# a turn so fine that every point would try 36,000 orientations
# expect: 12:8: step must be at least 1 deg
# hint: a step of 0.01 deg tries 36,000 turns at every point; 1 deg is 360
import "lib/cell"

part A { mass 1 kg }
assembly X {
  join A -> X { task t: hold A at bench }
}
settings {
  step 0.01 deg
}
