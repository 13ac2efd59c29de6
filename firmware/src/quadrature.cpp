// Transition table of the 4x quadrature decoder.
#include "quadrature.h"

namespace kiwi {

// prev\new:          00  01  10  11
const int8_t QuadratureDecoder::kStep[16] = {
    0,  +1, -1, 2,   // 00
    -1, 0,  2,  +1,  // 01
    +1, 2,  0,  -1,  // 10
    2,  -1, +1, 0,   // 11
};

}  // namespace kiwi
