#include "progress_display.h"

#include "autodt/io/json_text.h"

#include <csignal>
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

namespace autodt::cli {
namespace {

CancelToken g_interrupt;

void on_sigint(int) {
  g_interrupt.cancel();
  std::signal(SIGINT, SIG_DFL);
}

std::string clock_text(double s) {
  if (s < 0) return "?";
  char buf[32];
  const long t = static_cast<long>(s + 0.5);
  std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

}  // namespace

ScopedInterrupt::ScopedInterrupt() { std::signal(SIGINT, on_sigint); }
ScopedInterrupt::~ScopedInterrupt() { std::signal(SIGINT, SIG_DFL); }
const CancelToken& ScopedInterrupt::token() const { return g_interrupt; }

ProgressCallback ProgressDisplay::callback() {
  return [this](const ProgressEvent& e) { show(e); };
}

void ProgressDisplay::finish() {
  if (line_open_) std::fputc('\n', stderr);
  line_open_ = false;
}

void ProgressDisplay::show(const ProgressEvent& e) {
  if (json_) {
    nlohmann::json j;
    if (!e.message.empty()) {
      j = {{"event", "message"}, {"stage", e.stage}, {"message", e.message}};
    } else {
      j = {{"event", "progress"}, {"stage", e.stage},     {"iteration", e.iteration}, {"total", e.total},
           {"losses", e.losses},  {"elapsed_s", e.elapsed_s}, {"eta_s", e.eta_s}};
    }
    std::cout << json_text(j) << std::endl;
    return;
  }
  if (!terminal_ && !lines_) return;
  if (!e.message.empty()) {
    finish();
    std::fprintf(stderr, "[%s] %s\n", e.stage.c_str(), e.message.c_str());
    return;
  }
  std::string losses;
  for (const auto& [k, v] : e.losses) {
    char buf[64];
    std::snprintf(buf, sizeof buf, " %s %.4g", k.c_str(), v);
    losses += buf;
  }
  if (terminal_) {
    const int width = 24;
    const int filled = e.total > 0 ? static_cast<int>(width * e.iteration / e.total) : 0;
    std::string bar(static_cast<size_t>(filled), '#');
    bar.resize(width, '.');
    std::fprintf(stderr, "\r\033[K%-10s [%s] %ld/%ld%s  %s eta %s", e.stage.c_str(), bar.c_str(), e.iteration, e.total,
                 losses.c_str(), clock_text(e.elapsed_s).c_str(), clock_text(e.eta_s).c_str());
    std::fflush(stderr);
    line_open_ = true;
    if (e.iteration == e.total) finish();
  } else if (e.stage != last_stage_ || e.iteration == e.total) {
    // Without a terminal: one line when a stage starts and one when it ends.
    std::fprintf(stderr, "[%s] %ld/%ld%s (%s)\n", e.stage.c_str(), e.iteration, e.total, losses.c_str(),
                 clock_text(e.elapsed_s).c_str());
  }
  last_stage_ = e.stage;
}

}  // namespace autodt::cli
