#include "features/feature_types.h"

namespace geoflow {

const char* descriptor_kind_name(DescriptorKind kind) {
  switch (kind) {
    case DescriptorKind::kBinary256:
      return "binary256";
    case DescriptorKind::kFloat:
      return "float";
  }
  return "unknown";
}

}  // namespace geoflow
