/*
 * fuzz_replay.c — the replay driver shared by every fuzz target when it is built without
 * libFuzzer: each file named on the command line is read whole and passed once to the target's
 * LLVMFuzzerTestOneInput (the seed corpus, as the ctest <target>_corpus). A file that cannot be
 * read, or is larger than the buffer (it would be replayed truncated), fails the run.
 */
#include <stdint.h>
#include <stdio.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int main(int argc, char **argv)
{
    static uint8_t buf[1 << 20];
    for (int i = 1; i < argc; ++i) {
        FILE *fp = fopen(argv[i], "rb");
        if (!fp) {
            perror(argv[i]);
            return 1;
        }
        size_t n = fread(buf, 1, sizeof buf, fp);
        int more = fgetc(fp) != EOF;
        fclose(fp);
        if (more) {
            fprintf(stderr, "%s: larger than the replay buffer (%zu bytes)\n", argv[i], sizeof buf);
            return 1;
        }
        LLVMFuzzerTestOneInput(buf, n);
    }
    fprintf(stderr, "%s: %d inputs replayed\n", argv[0], argc - 1);
    return 0;
}
