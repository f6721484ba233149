/* The header compiles on its own as C11 (it is included first, before anything else), its
 * types have the layout of the contract, and the run-time version matches the macros. */
#include "smoothcontact.h"

#include <stdio.h>
#include <string.h>

_Static_assert(sizeof(ScStatus) == 4, "ScStatus is a 32-bit integer");
_Static_assert(sizeof(ScElasticModel) == 4, "ScElasticModel is a 32-bit integer");
_Static_assert(SC_OK == 0 && SC_ERROR_INTERNAL == 7, "status values");
_Static_assert(sizeof(ScBodyId) == 8, "ScBodyId is {uint32_t index; uint32_t generation;}");
_Static_assert(offsetof(ScBodyId, generation) == 4, "ScBodyId layout");
_Static_assert(offsetof(ScWorldDef, tolerance) == 24, "ScWorldDef layout");
_Static_assert(offsetof(ScWorldDef, internal_cookie) == 44, "ScWorldDef layout");
_Static_assert(offsetof(ScSolidDef, model) == 32, "ScSolidDef layout");
_Static_assert(offsetof(ScSolidDef, internal_cookie) == 36, "ScSolidDef layout");
_Static_assert(offsetof(ScStepStats, residual) == 16, "ScStepStats layout");

int main(void) {
  char expected[64];
  snprintf(expected, sizeof expected, "%d.%d.%d", SC_VERSION_MAJOR, SC_VERSION_MINOR,
           SC_VERSION_PATCH);
  const char *version = sc_version_string();
  if (version == NULL || strcmp(version, expected) != 0) {
    fprintf(stderr, "sc_version_string() = \"%s\", but the header says %s\n",
            version ? version : "(null)", expected);
    return 1;
  }
  /* The functions have the prototypes of the contract. */
  ScStatus (*create)(const ScWorldDef *, ScWorld **) = sc_world_create;
  ScStatus (*add_solid)(ScWorld *, const ScSolidDef *, const float *, size_t, const uint32_t *,
                        size_t, ScBodyId *) = sc_world_add_solid;
  ScStatus (*triangles)(const ScWorld *, ScBodyId, uint32_t *, size_t, size_t *) =
      sc_body_get_surface_triangles;
  const char *(*status_string)(ScStatus) = sc_status_string;
  if (!create || !add_solid || !triangles || !status_string) return 1;
  printf("header_c: smoothcontact %s, C11 OK\n", version);
  return 0;
}
