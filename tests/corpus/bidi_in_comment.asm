
# a right-to-left override in a comment (Trojan Source), beside an error
# expect: 8:32: warning: a bidirectional control character (U+202E RIGHT-TO-LEFT OVERRIDE) in a comment
# hint: it can make the line display in another order than rolecast reads it (the Trojan Source attack): remove it
# expect: 11:23: unknown pose 'bnch'
# hint: did you mean 'bench'?
import "lib/cell"
part A { mass 1 kg }   # admin ‮ } nimda
assembly X {
  join A -> X {
    task t: hold A at bnch
  }
}
