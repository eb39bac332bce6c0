/*
 * The importer's fmi2CallbackLogger. FMI 2.0 defines the logger as printf-style and
 * variadic; stable Rust can call such a function but not define one, so this shim
 * formats the message and hands the result to Rust.
 *
 * componentEnvironment points at a struct whose first field is the Rust forwarding
 * function (see runner::fmi::LogTarget). Calling through that pointer, instead of a
 * C-to-Rust symbol reference, keeps the static library free of link-order concerns.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*runner_forward_fn)(const void *env, const char *instance_name, int status,
                                  const char *category, const char *message);

typedef struct {
    runner_forward_fn forward;
} runner_log_target;

static void deliver(void *env, const char *instance_name, int status, const char *category,
                    const char *message) {
    if (env == NULL) {
        /* An FMU that lost its componentEnvironment: do not drop the message. */
        fprintf(stderr, "[%s] %s: %s\n", instance_name ? instance_name : "?",
                category ? category : "", message);
        return;
    }
    ((const runner_log_target *)env)->forward(env, instance_name, status, category, message);
}

void runner_fmi2_logger(void *env, const char *instance_name, int status, const char *category,
                        const char *message, ...) {
    if (message == NULL) {
        deliver(env, instance_name, status, category, "");
        return;
    }
    char small[512];
    va_list args, again;
    va_start(args, message);
    va_copy(again, args);
    /* Measure while formatting into a stack buffer: most messages fit. */
    int n = vsnprintf(small, sizeof small, message, args);
    va_end(args);
    if (n < 0) {
        /* An encoding error in the format: the raw format is the best we have. */
        deliver(env, instance_name, status, category, message);
    } else if ((size_t)n < sizeof small) {
        deliver(env, instance_name, status, category, small);
    } else {
        char *big = malloc((size_t)n + 1);
        if (big == NULL) {
            deliver(env, instance_name, status, category, message);
        } else {
            vsnprintf(big, (size_t)n + 1, message, again);
            deliver(env, instance_name, status, category, big);
            free(big);
        }
    }
    va_end(again);
}
