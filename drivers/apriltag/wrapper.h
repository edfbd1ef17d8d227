/* The only headers the bindings are generated from: Debian's own (3.3.0), so struct
   layouts (e.g. `bool` fields that 3.2.0 declared `int`) match the installed library. */
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
