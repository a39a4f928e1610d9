/* cmd_serve.c — `archsim serve`: the archsimd daemon under the archsim name (same flags). */
#include "cli.h"

#ifdef ARCHSIM_HAVE_SERVER
#include "archsimd.h"

int cli_cmd_serve(int argc, char **argv)
{
    return srv_main(argc, argv);
}

#else /* built without the service (ARCHSIM_BUILD_SERVER=OFF) */

int cli_cmd_serve(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    cli_message("serve: this archsim was built without the service (ARCHSIM_BUILD_SERVER=OFF)");
    return CLI_EXIT_FAILURE;
}

#endif
