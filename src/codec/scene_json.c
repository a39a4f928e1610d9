/* scene_json.c — scene JSON decoding (in progress). */
#include "codec.h"

void codec_global_init(void)
{
    json_object_seed(0);
}
