
# a seed CP-SAT cannot take
# expect: 12:8: seed must be at most 2,147,483,647
# hint: the solver (CP-SAT) takes a 32-bit seed
import "lib/cell"

part A { mass 1 kg }
assembly X {
  join A -> X { task t: hold A at bench }
}
settings {
  seed 1e12
}
