/* tree.h - `fdi tree`: a symptom tree's weights learnt from fdi mc's per-run CSV. */
#ifndef FDI_TREE_H
#define FDI_TREE_H

extern const char *const fdi_tree_usage;

/* argv[0] is "tree"; returns the exit status (0, 2 usage, 3 bad data). */
int fdi_tree_main(int argc, char **argv);

#endif
