/*
 * The FMI 2.0 logger callback.
 *
 * fmi2CallbackLogger is C-variadic: the FMU passes a printf format and its arguments.
 * Stable Rust cannot define a variadic function, so this file formats the message with
 * vsnprintf and forwards the finished text to a plain Rust function. It links to nothing
 * in Rust: the componentEnvironment the master passes to fmi2Instantiate points at a
 * struct whose first member is the Rust sink, so there is no symbol for the linker to
 * resolve backwards from C into Rust.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*cosim_sink_fn)(void *env, const char *instance_name, int status,
                                   const char *category, const char *message);

/* The first member of the Rust `LogContext` (which is #[repr(C)]). */
typedef struct {
    cosim_sink_fn sink;
} cosim_env_header;

static void deliver(void *env, const char *instance_name, int status, const char *category,
                    const char *message) {
    if (env == NULL) {
        /* An FMU that drops its componentEnvironment still gets its message seen. */
        fprintf(stderr, "[%s] %s: %s\n", instance_name ? instance_name : "?",
                category ? category : "", message);
        return;
    }
    ((cosim_env_header *)env)->sink(env, instance_name, status, category, message);
}

void cosim_fmi2_logger(void *env, const char *instance_name, int status,
                            const char *category, const char *message, ...) {
    char small[1024];
    va_list args;
    int needed;

    if (message == NULL) {
        deliver(env, instance_name, status, category, "");
        return;
    }
    va_start(args, message);
    needed = vsnprintf(small, sizeof small, message, args);
    va_end(args);
    if (needed < 0) {
        /* An encoding error: show the unformatted text rather than nothing. */
        deliver(env, instance_name, status, category, message);
        return;
    }
    if ((size_t)needed < sizeof small) {
        deliver(env, instance_name, status, category, small);
        return;
    }
    {
        char *large = malloc((size_t)needed + 1);
        if (large == NULL) {
            deliver(env, instance_name, status, category, small); /* truncated */
            return;
        }
        va_start(args, message);
        vsnprintf(large, (size_t)needed + 1, message, args);
        va_end(args);
        deliver(env, instance_name, status, category, large);
        free(large);
    }
}
