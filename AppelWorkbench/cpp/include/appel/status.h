// Status codes the core returns instead of throwing; the Python facade turns them into AppelError.
#pragma once

namespace appel {

enum class Status : int {
  Ok = 0,
  NonFiniteVertex = 1,
  DegenerateCamera = 2,
  BadIndex = 3,
  EmptyScene = 4,
  Cancelled = 5,
};

inline const char* StatusName(Status s) {
  switch (s) {
    case Status::Ok: return "Ok";
    case Status::NonFiniteVertex: return "NonFiniteVertex";
    case Status::DegenerateCamera: return "DegenerateCamera";
    case Status::BadIndex: return "BadIndex";
    case Status::EmptyScene: return "EmptyScene";
    case Status::Cancelled: return "Cancelled";
  }
  return "Unknown";
}

}  // namespace appel
