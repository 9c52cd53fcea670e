/* Consumer of the installed C ABI: version check, then a context without MPI created and
 * destroyed. */
#include <fluidray/fluidray.h>
#include <stdio.h>

int main(void) {
    fluidray_config config;
    fluidray_context ctx = NULL;
    if (fluidray_abi_version() != FLUIDRAY_ABI_VERSION) return 1;
    if (fluidray_config_init(&config) != FLUIDRAY_SUCCESS) return 1;
    if (fluidray_context_create(&config, &ctx) != FLUIDRAY_SUCCESS) {
        fprintf(stderr, "%s\n", fluidray_get_last_error(NULL));
        return 1;
    }
    printf("fluidray %s (ABI %d)\n", fluidray_version_string(), (int)fluidray_abi_version());
    return fluidray_context_destroy(ctx) == FLUIDRAY_SUCCESS ? 0 : 1;
}
