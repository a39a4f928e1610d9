/* archsimd.c — the daemon's entry point; everything else is in srv_main (main.c). */
#include "archsimd.h"

int main(int argc, char **argv)
{
    return srv_main(argc, argv);
}
