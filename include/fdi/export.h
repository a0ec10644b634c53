/*
 * fdi/export.h - FDI_API marks what the fdi libraries export.
 *
 * The libraries are built with -fvisibility=hidden: a function or object is visible to a program
 * or plugin linked against the shared libraries only when its public declaration, in one of the
 * headers of include/fdi/, carries FDI_API. Everything else is internal to the library that
 * defines it, so the link, not a convention, keeps hosts on the public API.
 */
#ifndef FDI_EXPORT_H
#define FDI_EXPORT_H

#if defined(__GNUC__)
#define FDI_API __attribute__((visibility("default")))
#else
#define FDI_API
#endif

#endif /* FDI_EXPORT_H */
