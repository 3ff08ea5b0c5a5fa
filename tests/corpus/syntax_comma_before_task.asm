
# a ',' after a chain runs into the next task
# expect: 11:11: expected a modifier (with, into, onto, at, for, force, load, both), 'parallel', 'task', 'together', ',' or '}', found ':'
# hint: a ',' continues the chain: remove the ',' before 'task'
import "lib/cell"

part A { mass 1 kg }
assembly X {
  join A -> X {
    task t: hold A at bench,
    task u: hold A at bench
  }
}
