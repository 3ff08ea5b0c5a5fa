
# digits of another script are not numbers (٣٩٢ would otherwise read as 392)
# expect: 7:15: unexpected character '٣'
# hint: numbers are written with the digits 0-9; '٣' is ARABIC-INDIC DIGIT THREE
import "lib/cell"

part A { mass ٣٩٢ g }
assembly X {
  join A -> X { task t: hold A at bench }
}
