// Timings of multiscale nominal-frequency recognition (src/raven/recognition,
// thesis 3.8). The goal: <= 20 us per object, signature and match,
// with the five-sign library, on one core (everything here is
// single-threaded).
//
// Objects: the evaluation's test images (five library signs and four
// distractors at 10, 25 and 50 m, sign_views.h), pre-rendered and cycled.
// Library: build/signs.ravenlib beside this binary when it exists (the
// default library, generated at build time), else the same views rendered
// here. Baseline in the same binary: NCC template matching with
// cv::matchTemplate against the same views (ncc_baseline.h); the ratio is
// printed as the counter "x_faster_than_ncc" of BM_RecognizeObject.
#include <unistd.h>

#include <array>
#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "raven/recognition/library_file.h"
#include "raven/recognition/ncc_baseline.h"
#include "raven/recognition/object_recognizer.h"
#include "raven/recognition/recognition_eval.h"
#include "raven/recognition/sign_views.h"

namespace {

namespace rec = raven::recognition;

struct Fixture {
  std::vector<rec::SignView> objects;
  std::unique_ptr<rec::ObjectLibrary> library;
  std::vector<rec::LabelledImage> views;  // the baseline's templates
  double ncc_us_per_object = 0;
};

std::filesystem::path DefaultLibraryPath(bool hd) {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  return exe.parent_path() / (hd ? "signs-hd.ravenlib" : "signs.ravenlib");
}

// hd: the test images and the library of the hd camera (1280x720: a sign is
// 83, 33 and 17 px across at 10, 25 and 50 m, so the warp to 16 px reads
// more pixels than at 160x120).
Fixture MakeFixture(bool hd) {
    Fixture x;
    rec::RecognitionEvalOptions eval;
    eval.images_per_sign = 8;
    if (hd) eval.camera = *rec::SignCameraByName("hd");
    x.objects = rec::RenderTestSet(eval);
    x.views = rec::AsLabelledImages(rec::RenderSignViewSet(rec::SignViewSetOptions{}, eval.camera));
    const std::filesystem::path path = DefaultLibraryPath(hd);
    if (!path.empty() && std::filesystem::exists(path))
      x.library = std::make_unique<rec::ObjectLibrary>(rec::ReadLibraryFile(path));
    else
      x.library = std::make_unique<rec::ObjectLibrary>(rec::BuildLibrary(x.views));
    // The baseline's time per object, once, for the ratio.
    rec::NccBaselineOptions ncc_options;
    ncc_options.leave_one_out = false;  // thresholds do not change the time
    rec::NccBaseline ncc(x.views, ncc_options);
    ncc.Classify(x.objects[0].image, x.objects[0].box);
    const auto start = std::chrono::steady_clock::now();
    for (const auto& o : x.objects) benchmark::DoNotOptimize(ncc.Classify(o.image, o.box).label_index);
    x.ncc_us_per_object =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count() / x.objects.size();
    return x;
}

Fixture& GetFixture(bool hd = false) {
  static Fixture raven = MakeFixture(false);
  if (!hd) return raven;
  static Fixture hd_fixture = MakeFixture(true);
  return hd_fixture;
}

// The signature alone (warp + 85 FFTs of 16..2 px on three planes +
// chromaticity).
void Signatures(benchmark::State& state, bool hd) {
  Fixture& f = GetFixture(hd);
  rec::SignatureWorkspace ws;
  rec::Signature sig;
  const rec::SignatureOptions options = f.library->signature;
  for (const auto& o : f.objects) rec::ComputeSignature(o.image, o.box, options, ws, sig);  // warm-up
  size_t i = 0;
  for (auto _ : state) {
    const rec::SignView& o = f.objects[i];
    rec::ComputeSignature(o.image, o.box, options, ws, sig);
    benchmark::DoNotOptimize(sig.values.data());
    i = (i + 1) % f.objects.size();
  }
  state.SetItemsProcessed(state.iterations());
}
void BM_Signature(benchmark::State& state) { Signatures(state, false); }
void BM_Signature_Hd(benchmark::State& state) { Signatures(state, true); }
BENCHMARK(BM_Signature)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Signature_Hd)->Unit(benchmark::kMicrosecond);

// The plain double-precision reference signature (direct DFT per tile), for
// scale.
void BM_SignatureReference(benchmark::State& state) {
  Fixture& f = GetFixture();
  const rec::SignatureOptions options = f.library->signature;
  size_t i = 0;
  for (auto _ : state) {
    const rec::SignView& o = f.objects[i];
    benchmark::DoNotOptimize(rec::ComputeSignatureReference(o.image, cv::Mat(), o.box, options).values.data());
    i = (i + 1) % f.objects.size();
  }
}
BENCHMARK(BM_SignatureReference)->Unit(benchmark::kMicrosecond);

// Signature and coarse-to-fine match: what the pipeline pays per object.
void RecognizeObjects(benchmark::State& state, rec::ThresholdMode mode, bool hd = false) {
  Fixture& f = GetFixture(hd);
  rec::RecognizerOptions options;
  options.mode = mode;
  rec::ObjectRecognizer recognizer(*f.library, options);
  rec::Recognition r;
  for (const auto& o : f.objects) recognizer.Recognize(o.image, o.box, r);  // warm-up
  size_t i = 0;
  int64_t compared = 0;
  std::array<int64_t, rec::kNumScales> survivors{};
  const auto start = std::chrono::steady_clock::now();
  for (auto _ : state) {
    const rec::SignView& o = f.objects[i];
    recognizer.Recognize(o.image, o.box, r);
    benchmark::DoNotOptimize(r.label_index);
    compared += r.candidates;
    for (int l = 0; l < rec::kNumScales; ++l) survivors[l] += r.survivors[l];
    i = (i + 1) % f.objects.size();
  }
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count() /
                    std::max<int64_t>(1, state.iterations());
  state.SetItemsProcessed(state.iterations());
  state.counters["x_faster_than_ncc"] = f.ncc_us_per_object / std::max(us, 1e-9);
  state.counters["views_in_size_range"] =
      benchmark::Counter(static_cast<double>(compared) / std::max<int64_t>(1, state.iterations()));
  state.counters["library_views"] = static_cast<double>(f.library->views.size());
  for (int l = 0; l < rec::kNumScales; ++l)
    state.counters["after_level_" + std::to_string(l)] =
        static_cast<double>(survivors[l]) / std::max<int64_t>(1, state.iterations());
}
void BM_RecognizeObject_PerScale(benchmark::State& state) {
  RecognizeObjects(state, rec::ThresholdMode::kPerScale);
}
void BM_RecognizeObject_Single(benchmark::State& state) { RecognizeObjects(state, rec::ThresholdMode::kSingle); }
BENCHMARK(BM_RecognizeObject_PerScale)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RecognizeObject_Single)->Unit(benchmark::kMicrosecond);
void BM_RecognizeObject_PerScale_Hd(benchmark::State& state) {
  RecognizeObjects(state, rec::ThresholdMode::kPerScale, /*hd=*/true);
}
BENCHMARK(BM_RecognizeObject_PerScale_Hd)->Unit(benchmark::kMicrosecond);

// The baseline: NCC template matching (cv::matchTemplate TM_CCOEFF_NORMED)
// of the object, resized to 16x16, against every view of the same library.
void BM_NccBaselineObject(benchmark::State& state) {
  Fixture& f = GetFixture();
  rec::NccBaselineOptions options;
  options.leave_one_out = false;  // thresholds do not change the time
  rec::NccBaseline ncc(f.views, options);
  size_t i = 0;
  for (auto _ : state) {
    const rec::SignView& o = f.objects[i];
    benchmark::DoNotOptimize(ncc.Classify(o.image, o.box).label_index);
    i = (i + 1) % f.objects.size();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_NccBaselineObject)->Unit(benchmark::kMicrosecond)->Iterations(200);

}  // namespace

namespace {
// The coarse-to-fine match alone, on signatures computed beforehand.
void Matches(benchmark::State& state, bool hd, bool use_avx2 = true) {
  Fixture& f = GetFixture(hd);
  rec::RecognizerOptions options;
  options.use_avx2 = use_avx2;
  rec::ObjectRecognizer recognizer(*f.library, options);
  state.SetLabel(recognizer.kernels());
  std::vector<rec::Signature> sigs(f.objects.size());
  std::vector<int> sizes(f.objects.size());
  rec::SignatureWorkspace ws;
  for (size_t i = 0; i < f.objects.size(); ++i) {
    rec::ComputeSignature(f.objects[i].image, f.objects[i].box, f.library->signature, ws, sigs[i]);
    sizes[i] = rec::EffectiveSizePx(f.objects[i].box.width, f.objects[i].box.height);
  }
  rec::Recognition r;
  size_t i = 0;
  for (auto _ : state) {
    recognizer.Recognize(sigs[i], sizes[i], r);
    benchmark::DoNotOptimize(r.label_index);
    i = (i + 1) % sigs.size();
  }
}
void BM_Match(benchmark::State& state) { Matches(state, false); }
void BM_Match_Hd(benchmark::State& state) { Matches(state, true); }
// The same with the portable (4-lane, SSE2) kernels: the baseline of the
// AVX2 + FMA ones (match_kernels.h), in the same process.
void BM_Match_Portable(benchmark::State& state) { Matches(state, false, false); }
void BM_Match_Hd_Portable(benchmark::State& state) { Matches(state, true, false); }
BENCHMARK(BM_Match)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Match_Hd)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Match_Portable)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Match_Hd_Portable)->Unit(benchmark::kMicrosecond);
}  // namespace
