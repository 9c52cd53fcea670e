/* nodlclose.c — LD_PRELOADed into the sanitizer long run: keeps OpenMPI's plugins mapped at exit,
 * so LeakSanitizer can name the plugin behind each of OpenMPI's own leaks and suppress it. */
int dlclose(void* handle);
int dlclose(void* handle) {
    (void)handle;
    return 0;
}
