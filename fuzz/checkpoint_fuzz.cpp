// A model checkpoint of the input's bytes: LoadCheckpoint (header, architecture config, parameter shapes
// against the file), LoadCvae (the generative baseline's: its config, joint limits and shapes) and
// LoadModelFile (what eval, demo and score read: the header's training settings too).
#include "fuzz/fuzz_support.h"
#include "learning/cvae.h"
#include "learning/model.h"
#include "methods/learning_data.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string file = (wts::fuzz::Scratch() / "model.wtsm").string();
  wts::fuzz::WriteBytes(file, wts::fuzz::AsText(data, size));
  wts::fuzz::Refusable([&] { wts::learning::LoadCheckpoint(file); });
  wts::fuzz::Refusable([&] { wts::learning::LoadCvae(file); });
  wts::fuzz::Refusable([&] {
    const wts::ModelFile model = wts::LoadModelFile(file);
    model.Field("skill");
    model.KeypointOptions();
  });
  return 0;
}
