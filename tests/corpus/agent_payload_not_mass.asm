
# a payload is a mass, more than zero
# expect: 12:45: payload expects a mass (kg, g), found 'N' (a force)
# expect: 13:46: payload must be more than zero
import "lib/cell"

part A { mass 1 kg }
assembly X {
  join A -> X { task t: hold A at bench }
}
robot arm { urdf "panda" skills all capacity 10 }
agent arm1 : arm { base (0, 0.8, 0) payload 30 N }
agent arm2 : arm { base (0, -0.8, 0) payload 0 kg }
