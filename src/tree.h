/* tree.h - `fdi tree`: a symptom tree's weights learnt from fdi mc's per-run CSV. */
#ifndef FDI_TREE_H
#define FDI_TREE_H

#include "cli.h"

extern const cli_spec fdi_tree_spec;

/* argv[0] is "tree": FDI_EXIT_USAGE, or FDI_EXIT_CONFIG for bad data. */
fdi_exit fdi_tree_main(int argc, char **argv);

#endif
