// Stage scheduling of `run` (see run_scheduler.hpp).
#include "run_scheduler.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>

#include "commands.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/io/json_io.hpp"

namespace umbrella::cli::run {
namespace fs = std::filesystem;
using json = nlohmann::json;

std::string RunPaths::path(const std::string& relative) const {
  return (fs::path(root) / relative).string();
}

namespace {

using Clock = std::chrono::steady_clock;

fs::file_time_type newest(const std::vector<std::string>& files) {
  fs::file_time_type t = fs::file_time_type::min();
  for (const auto& f : files) t = std::max(t, fs::last_write_time(f));
  return t;
}

}  // namespace

StageRecord StageRunner::run(const Stage& s) {
  StageRecord rec;
  rec.name = s.name;
  rec.outputs = s.outputs;
  const auto t0 = Clock::now();
  if (!force_ && up_to_date(s)) {
    rec.skipped = true;
    rec.status = "up to date";
    spdlog::info("[{}] up to date, skipped (--force redoes it)", s.name);
    return rec;
  }
  std::error_code ec;
  fs::remove(stamp_path(s.name), ec);  // an interrupted stage must never look finished
  spdlog::info("[{}] running", s.name);
  try {
    rec.message = s.body();
    for (const auto& o : s.outputs)  // a stage that promised a file wrote it
      if (!fs::exists(paths_.path(o))) throw Error(str_cat("[", s.name, "] did not write ", paths_.path(o)));
    io::write_json(stamp_path(s.name), {{"stage", s.name}, {"settings", s.settings}, {"outputs", s.outputs}});
    if (!rec.message.empty()) {
      rec.status = "not converged";
      spdlog::warn("[{}] {}; the run goes on", s.name, rec.message);
    }
  } catch (const std::exception& e) {
    rec.status = "failed";
    rec.message = e.what();
    rec.exit_code = exit_code_for(e);
    rec.error = std::current_exception();
  }
  rec.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return rec;
}

std::string StageRunner::stamp_path(const std::string& stage) const {
  return paths_.path(".stages/" + stage + ".json");
}

bool StageRunner::up_to_date(const Stage& s) const {
  const std::string stamp = stamp_path(s.name);
  if (!fs::exists(stamp)) return false;
  json j;
  try {
    j = io::read_json(stamp);
  } catch (const std::exception&) {
    return false;
  }
  if (j.value("settings", json()) != s.settings || j.value("outputs", json()) != json(s.outputs))
    return false;
  std::vector<std::string> outs;
  for (const auto& o : s.outputs) {
    if (!fs::exists(paths_.path(o))) return false;
    outs.push_back(paths_.path(o));
  }
  outs.push_back(stamp);
  fs::file_time_type oldest_out = fs::file_time_type::max();
  for (const auto& o : outs) oldest_out = std::min(oldest_out, fs::last_write_time(o));
  return s.inputs.empty() || newest(s.inputs) <= oldest_out;
}

json stage_json(const StageRecord& r) {
  json j = {{"stage", r.name},
            {"skipped", r.skipped},
            {"status", r.status},
            {"seconds", r.seconds},
            {"outputs", r.outputs}};
  if (!r.message.empty()) j["message"] = r.message;
  if (r.status == "failed") j["exit_code"] = r.exit_code;
  return j;
}

}  // namespace umbrella::cli::run
