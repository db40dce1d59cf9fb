// The error type of bad user input, thrown by every reader in core (manifests,
// board, pose, camera and image files, output paths).
#pragma once

#include <stdexcept>

namespace rwhe {

// Bad user input (files, manifests, data): the CLI prints what() and exits 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace rwhe
