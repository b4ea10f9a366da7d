#ifndef POINTCULL_SERVICE_MODELS_DEFAULT_MODEL_H_
#define POINTCULL_SERVICE_MODELS_DEFAULT_MODEL_H_

namespace pointcull::service {

/// The built-in model (the paper's six objects, trained on the simulator), embedded at build time
/// so pointcull-server classifies out of the box with no --model and no files beside it.
const char* DefaultModelText();

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_MODELS_DEFAULT_MODEL_H_
