/* libclang_probe LIBCLANG: does this libclang do what fmi-sys's bindgen asks of it?
 *
 * Loads the library as clang-sys does at run time (dlopen), then parses a file that
 * includes <stddef.h> and <stdlib.h> (the FMI 2.0 headers do) with no extra arguments.
 * Exit 0 when the parse has no error; otherwise prints one line saying why and exits 1.
 * A libclang without its resource headers (Debian's libclang1-N without
 * libclang-common-N-dev) fails here exactly as bindgen does ("'stddef.h' file not found").
 *
 * Only the few libclang entry points it needs, by dlsym, so that it builds with a plain
 * C compiler and no clang headers (scripts/prereq.sh compiles it on the fly). */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef void *(*create_index_t)(int, int);
typedef void *(*parse_t)(void *, const char *, const char *const *, int, void *, unsigned,
                         unsigned);
typedef unsigned (*num_diag_t)(void *);
typedef void *(*get_diag_t)(void *, unsigned);
typedef int (*severity_t)(void *);
typedef void (*dispose_t)(void *);

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: libclang_probe LIBCLANG\n");
        return 2;
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        printf("cannot load %s: %s\n", argv[1], dlerror());
        return 1;
    }
    create_index_t create_index = (create_index_t)dlsym(lib, "clang_createIndex");
    parse_t parse = (parse_t)dlsym(lib, "clang_parseTranslationUnit");
    num_diag_t num_diag = (num_diag_t)dlsym(lib, "clang_getNumDiagnostics");
    get_diag_t get_diag = (get_diag_t)dlsym(lib, "clang_getDiagnostic");
    severity_t severity = (severity_t)dlsym(lib, "clang_getDiagnosticSeverity");
    if (!create_index || !parse || !num_diag || !get_diag || !severity) {
        printf("%s is not libclang (no clang_parseTranslationUnit & co.)\n", argv[1]);
        return 1;
    }
    char path[] = "/tmp/libclang_probe_XXXXXX.h";
    int fd = mkstemps(path, 2);
    if (fd < 0) {
        printf("cannot create a temporary header\n");
        return 1;
    }
    const char *text = "#include <stddef.h>\n#include <stdlib.h>\nsize_t probe_size;\n";
    if (write(fd, text, strlen(text)) != (ssize_t)strlen(text)) {
        close(fd);
        unlink(path);
        printf("cannot write a temporary header\n");
        return 1;
    }
    close(fd);
    void *index = create_index(0, 0);
    void *tu = index ? parse(index, path, NULL, 0, NULL, 0, 0) : NULL;
    unlink(path);
    if (!tu) {
        printf("%s could not parse a C header\n", argv[1]);
        return 1;
    }
    unsigned errors = 0;
    for (unsigned i = 0; i < num_diag(tu); i++) {
        /* CXDiagnostic_Error = 3, CXDiagnostic_Fatal = 4 */
        if (severity(get_diag(tu, i)) >= 3) errors++;
    }
    if (errors) {
        printf("%s cannot parse <stddef.h>/<stdlib.h> (%u error(s)): its clang resource headers "
               "are missing\n",
               argv[1], errors);
        return 1;
    }
    return 0;
}
