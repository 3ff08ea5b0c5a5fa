
# more points on the sphere than an index can afford
# expect: 11:11: samples must be at most 10,000
import "lib/cell"

part A { mass 1 kg }
assembly X {
  join A -> X { task t: hold A at bench }
}
settings {
  samples 100000
}
