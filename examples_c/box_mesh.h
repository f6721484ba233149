/* A small tet-mesh generator for the examples: the box [lo, hi] split into nx x ny x nz
 * cells of 6 tets each (Kuhn subdivision: conforming, every tet positively oriented).
 * Vertex (i, j, k) has index i + (nx + 1) * (j + (ny + 1) * k). */
#ifndef SC_EXAMPLES_BOX_MESH_H
#define SC_EXAMPLES_BOX_MESH_H

#include <stdint.h>
#include <stdlib.h>

typedef struct BoxMesh {
  size_t vertex_count;
  size_t tet_count;
  float *positions; /* 3 per vertex */
  uint32_t *tets;   /* 4 per tet */
  int n[3];
} BoxMesh;

static inline uint32_t box_vertex(const BoxMesh *m, int i, int j, int k) {
  return (uint32_t)(i + (m->n[0] + 1) * (j + (m->n[1] + 1) * k));
}

static inline double box_det(const float *p, const uint32_t *t) {
  const float *a = p + 3 * t[0], *b = p + 3 * t[1], *c = p + 3 * t[2], *d = p + 3 * t[3];
  double u[3], v[3], w[3];
  for (int r = 0; r < 3; ++r) {
    u[r] = (double)b[r] - a[r];
    v[r] = (double)c[r] - a[r];
    w[r] = (double)d[r] - a[r];
  }
  return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
         u[2] * (v[0] * w[1] - v[1] * w[0]);
}

/* Returns 0 on success (allocation failure: -1). Free with box_mesh_free. */
static inline int box_mesh_make(BoxMesh *m, const double lo[3], const double hi[3], int nx, int ny,
                                int nz) {
  static const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  m->n[0] = nx;
  m->n[1] = ny;
  m->n[2] = nz;
  m->vertex_count = (size_t)(nx + 1) * (size_t)(ny + 1) * (size_t)(nz + 1);
  m->tet_count = 6 * (size_t)nx * (size_t)ny * (size_t)nz;
  m->positions = (float *)malloc(3 * m->vertex_count * sizeof(float));
  m->tets = (uint32_t *)malloc(4 * m->tet_count * sizeof(uint32_t));
  if (!m->positions || !m->tets) return -1;
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) {
        float *p = m->positions + 3 * box_vertex(m, i, j, k);
        p[0] = (float)(lo[0] + (hi[0] - lo[0]) * i / nx);
        p[1] = (float)(lo[1] + (hi[1] - lo[1]) * j / ny);
        p[2] = (float)(lo[2] + (hi[2] - lo[2]) * k / nz);
      }
  uint32_t *t = m->tets;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        for (int q = 0; q < 6; ++q, t += 4) {
          int c[3] = {i, j, k};
          t[0] = box_vertex(m, c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            c[perms[q][s]] += 1;
            t[s + 1] = box_vertex(m, c[0], c[1], c[2]);
          }
          if (box_det(m->positions, t) < 0) {
            uint32_t swap = t[2];
            t[2] = t[3];
            t[3] = swap;
          }
        }
  return 0;
}

static inline void box_mesh_free(BoxMesh *m) {
  free(m->positions);
  free(m->tets);
  m->positions = NULL;
  m->tets = NULL;
}

#endif
