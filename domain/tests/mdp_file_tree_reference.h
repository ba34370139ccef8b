/* Test-only: the earlier tree-based MDP reader (mdp_file_tree_reference.c). */
#ifndef MEMTIRL_MDP_FILE_TREE_REFERENCE_H
#define MEMTIRL_MDP_FILE_TREE_REFERENCE_H

#include <stddef.h>

#include "memtirl/mdp_file.h"

#ifdef __cplusplus
extern "C" {
#endif
int mdp_file_read_tree(const char *path, mdp_file_t *out, char *err, size_t errlen);
#ifdef __cplusplus
}
#endif
#endif
