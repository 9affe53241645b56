#include "core/matching/composition.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <queue>
#include <optional>
#include <sstream>
#include <tuple>

#include <nlohmann/json.hpp>

#include "core/io/checked_math.h"
#include "core/io/error.h"
#include "core/io/json_file.h"
#include "core/io/limits.h"

namespace sbmpd {
namespace {

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

// "10s", "10", "300f", "2.5 s" -> bound: a decimal number (digits with an optional fraction, or
// a fraction alone) and an optional unit, spaces around. A hand-written scanner (no regex:
// linear, no recursion, whatever the text's length).
bool ParseQuantity(const std::string& text, DurationBound* out) {
  const std::string t = Trim(text);
  size_t p = 0;
  auto digits = [&] {
    const size_t b = p;
    while (p < t.size() && t[p] >= '0' && t[p] <= '9') ++p;
    return p - b;
  };
  const size_t whole = digits();
  size_t frac = 0;
  bool dot = false;
  if (p < t.size() && t[p] == '.') {
    dot = true;
    ++p;
    frac = digits();
  }
  if (whole == 0 && (!dot || frac == 0)) return false;
  const std::string number = t.substr(0, p);
  while (p < t.size() && (t[p] == ' ' || t[p] == '\t')) ++p;
  bool frames = false;
  if (p < t.size() && (t[p] == 's' || t[p] == 'f')) frames = t[p++] == 'f';
  if (p != t.size()) return false;
  const double v = std::strtod(number.c_str(), nullptr);
  if (!std::isfinite(v)) return false;
  out->value = v;
  out->in_frames = frames;
  return true;
}

bool IsNameChar(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '.' ||
         c == ':' || c == '-';
}

// Frames of a duration bound at `fps`: ceil for a lower bound, floor for an upper one, saturated
// to [0, kMaxFrames] (a bound of 1e300 s is "more than any clip", not an overflow).
int64_t BoundFrames(const DurationBound& b, double fps, bool lower) {
  const double f = b.in_frames ? b.value : b.value * fps;
  const auto r = lower ? SaturatingCeil(f - 1e-9, 0, kMaxFrames) : SaturatingFloor(f + 1e-9, 0, kMaxFrames);
  return r ? *r : 0;
}

std::string Describe(const DurationBound& b) {
  char buf[48];
  if (b.in_frames) std::snprintf(buf, sizeof(buf), "%g frames", b.value);
  else std::snprintf(buf, sizeof(buf), "%g s", b.value);
  return buf;
}

}  // namespace

std::vector<ScriptStep> ParseScript(const std::string& text_in, const std::string& src) {
  std::vector<ScriptStep> steps;
  const std::string text = Trim(text_in);
  if (!text.empty() && text[0] == '{') {
    const nlohmann::json j = ParseJsonText(text, src);
    if (!j.is_object() || !j.contains("steps") || !j["steps"].is_array()) throw Error(src, "expected {\"steps\": [...]}");
    if (static_cast<int64_t>(j["steps"].size()) > kMaxScriptSteps)
      throw Error(src, "more than " + std::to_string(kMaxScriptSteps) + " steps (docs/limits.md)");
    for (size_t k = 0; k < j["steps"].size(); ++k) {
      const auto& js = j["steps"][k];
      const std::string where = "step " + std::to_string(k + 1);
      if (!js.is_object() || !js.contains("name") || !js["name"].is_string())
        throw Error(src, where + ": needs a \"name\" string");
      ScriptStep s;
      s.name = s.text = js["name"].get<std::string>();
      if (s.name.empty()) throw Error(src, where + ": empty \"name\"");
      auto number = [&](const char* key, DurationBound* b, bool frames) {
        if (!js.contains(key)) return;
        const double v = JsonNumber(js, key, 0.0, 1e300, src, where + ": ");
        if (b->set()) throw Error(src, where + ": give a bound in seconds or in frames, not both");
        b->value = v;
        b->in_frames = frames;
      };
      number("min_s", &s.min, false);
      number("min_frames", &s.min, true);
      number("max_s", &s.max, false);
      number("max_frames", &s.max, true);
      steps.push_back(s);
    }
  } else {
    std::string flat;
    std::istringstream lines(text);
    for (std::string line; std::getline(lines, line);) {
      const auto hash = line.find('#');
      flat += (hash == std::string::npos ? line : line.substr(0, hash)) + " ";
    }
    size_t pos = 0;
    std::vector<std::string> parts;
    while (true) {
      const auto arrow = flat.find("->", pos);
      parts.push_back(Trim(flat.substr(pos, arrow == std::string::npos ? std::string::npos : arrow - pos)));
      if (arrow == std::string::npos) break;
      pos = arrow + 2;
    }
    if (static_cast<int64_t>(parts.size()) > kMaxScriptSteps)
      throw Error(src, "more than " + std::to_string(kMaxScriptSteps) + " steps (docs/limits.md)");
    for (size_t k = 0; k < parts.size(); ++k) {
      const std::string& part = parts[k];
      const std::string where = "step " + std::to_string(k + 1) + " " + Quoted(part);
      if (part.empty()) throw Error(src, "step " + std::to_string(k + 1) + ": empty (a stray '->'?)");
      if (static_cast<int64_t>(part.size()) > kMaxScriptStepChars)
        throw Error(src, where + ": longer than " + std::to_string(kMaxScriptStepChars) + " characters (docs/limits.md)");
      // NAME, then optionally spaces and "(BOUNDS)" closing the step.
      size_t name_end = 0;
      while (name_end < part.size() && IsNameChar(part[name_end])) ++name_end;
      size_t open = name_end;
      while (open < part.size() && (part[open] == ' ' || part[open] == '\t')) ++open;
      const bool has_bounds = open < part.size();
      if (name_end == 0 || (has_bounds && (part[open] != '(' || part.back() != ')' || open + 1 >= part.size())))
        throw Error(src, where + ": expected NAME or NAME(>=10s), NAME(<=90f), NAME(2s..4s)");
      ScriptStep s;
      s.name = part.substr(0, name_end);
      s.text = part;
      if (has_bounds) {
        std::istringstream bounds(part.substr(open + 1, part.size() - open - 2));
        for (std::string b; std::getline(bounds, b, ',');) {
          b = Trim(b);
          DurationBound lo, hi;
          bool ok = false;
          if (b.rfind(">=", 0) == 0) {
            ok = ParseQuantity(b.substr(2), &lo);
          } else if (b.rfind("<=", 0) == 0) {
            ok = ParseQuantity(b.substr(2), &hi);
          } else if (b.rfind("=", 0) == 0) {
            ok = ParseQuantity(b.substr(1), &lo);
            hi = lo;
          } else if (const auto dots = b.find(".."); dots != std::string::npos) {
            ok = ParseQuantity(b.substr(0, dots), &lo) && ParseQuantity(b.substr(dots + 2), &hi);
            // "2..4s": the unit written once applies to both.
            if (ok && !lo.in_frames && hi.in_frames && b.substr(0, dots).find('s') == std::string::npos) lo.in_frames = true;
          }
          if (!ok) throw Error(src, where + ": cannot read the duration " + Quoted(b) + " (>=X, <=X, =X or X..Y; X in s or f)");
          if (lo.set()) {
            if (s.min.set()) throw Error(src, where + ": two lower bounds");
            s.min = lo;
          }
          if (hi.set()) {
            if (s.max.set()) throw Error(src, where + ": two upper bounds");
            s.max = hi;
          }
        }
      }
      steps.push_back(s);
    }
  }
  if (steps.empty()) throw Error(src, "the script has no steps");
  return steps;
}

namespace {

// The frame ranges a step plays: its label's ranges in every clip, or else the whole clip of that
// name (none when it names neither, or an empty clip).
std::vector<std::pair<int, FrameRange>> StepRanges(const ClipSet& set, const ScriptStep& step) {
  std::vector<std::pair<int, FrameRange>> ranges;
  for (size_t c = 0; c < set.clips.size(); ++c) {
    const auto it = set.clips[c].labels.find(step.name);
    if (it != set.clips[c].labels.end())
      for (const FrameRange& r : it->second) ranges.emplace_back(static_cast<int>(c), r);
  }
  if (ranges.empty()) {
    const int c = set.Find(step.name);
    if (c >= 0 && set.clips[c].frames > 0) ranges.emplace_back(c, FrameRange{0, set.clips[c].frames - 1});
  }
  return ranges;
}

std::string StepLabel(const std::vector<ScriptStep>& script, size_t k) {
  return "step " + std::to_string(k + 1) + " " + Quoted(script[k].text);
}

}  // namespace

void CheckScript(const ClipSet& set, const std::vector<ScriptStep>& script) {
  if (set.clips.empty()) throw Error("compose: no clips");
  if (script.empty()) throw Error("script: no steps");
  const double fps = set.clips.front().fps;
  for (const Clip& c : set.clips)
    if (std::abs(c.fps - fps) > 1e-9)
      throw Error("compose: clip '" + c.name + "' has another frame rate than '" + set.clips.front().name +
                  "' (resample the clips to one rate)");
  for (size_t k = 0; k < script.size(); ++k) {
    if (!StepRanges(set, script[k]).empty()) continue;
    std::string known;
    for (const Clip& c : set.clips) {
      known += (known.empty() ? "" : ", ") + c.name;
      for (const auto& [name, r] : c.labels) known += ", " + name;
    }
    throw Error("script: " + StepLabel(script, k) + ": no clip or label named '" + script[k].name + "' (known: " + known + ")");
  }
}

Playlist Compose(const ClipSet& set, const std::vector<ClipCut>& cuts, const std::vector<ScriptStep>& script,
                 const ComposeOptions& options, const std::string& script_text) {
  CheckScript(set, script);
  const double fps = set.clips.front().fps;
  const size_t num_clips = set.clips.size();
  const std::vector<int64_t> first_node = ClipFirstNodes(ClipFrameCounts(set));
  const int64_t n = first_node.back();
  auto clip_of = [&](int64_t v) {
    return static_cast<int>(std::upper_bound(first_node.begin(), first_node.end(), v) - first_node.begin()) - 1;
  };

  // Each step: its frames (local index per node), duration bounds in frames, range ends.
  const size_t K = script.size();
  // Every step keeps a per-frame index: K x n entries, bounded like the search itself.
  if (const auto cells = CheckedMul(static_cast<int64_t>(K), n); !cells || *cells > options.max_states)
    throw Error("compose: " + std::to_string(K) + " steps over " + std::to_string(n) +
                " frames exceed the search's size limit: use fewer steps or shorter clips");
  struct StepFrames {
    std::vector<int32_t> local;       // per node, -1 outside the step
    std::vector<int64_t> nodes;       // local -> node
    std::vector<uint8_t> range_end;   // local: last frame of one of its ranges
    std::vector<int64_t> range_starts;  // nodes
    int64_t min_frames = 1, max_frames = -1, cap = 1;
    int64_t base = 0;                 // first state index
  };
  std::vector<StepFrames> steps(K);
  auto label = [&](size_t k) { return StepLabel(script, k); };
  auto to_frames = [&](const DurationBound& b, bool lower) { return BoundFrames(b, fps, lower); };
  int64_t total_states = 0;
  for (size_t k = 0; k < K; ++k) {
    StepFrames& s = steps[k];
    const std::vector<std::pair<int, FrameRange>> ranges = StepRanges(set, script[k]);  // not empty: CheckScript
    s.local.assign(n, -1);
    for (const auto& [c, r] : ranges) {
      for (int64_t f = r.first; f <= r.last; ++f) {
        const int64_t v = first_node[c] + f;
        if (s.local[v] < 0) {
          s.local[v] = static_cast<int32_t>(s.nodes.size());
          s.nodes.push_back(v);
          s.range_end.push_back(0);
        }
      }
      s.range_end[s.local[first_node[c] + r.last]] = 1;
      s.range_starts.push_back(first_node[c] + r.first);
    }
    if (script[k].min.set()) {
      const double f = script[k].min.in_frames ? script[k].min.value : script[k].min.value * fps;
      if (!(f <= static_cast<double>(kMaxFrames)))
        throw Error("script: " + label(k) + ": the lower bound " + Describe(script[k].min) + " is more than the " +
                    std::to_string(kMaxFrames) + "-frame limit (docs/limits.md)");
      s.min_frames = std::max<int64_t>(1, to_frames(script[k].min, true));
    }
    if (script[k].max.set()) {
      s.max_frames = to_frames(script[k].max, false);
      if (s.max_frames < 1) throw Error("script: " + label(k) + ": the upper bound allows no frame at all");
      if (s.max_frames < s.min_frames) throw Error("script: " + label(k) + ": the upper bound is below the lower bound");
    }
    s.cap = s.max_frames > 0 ? s.max_frames : s.min_frames;
    s.base = total_states;
    const auto step_states = CheckedMul(static_cast<int64_t>(s.nodes.size()), s.cap);
    const auto sum = step_states ? CheckedAdd(total_states, *step_states) : std::nullopt;
    if (!sum || *sum > options.max_states)
      throw Error("compose: the search would need " +
                  (sum ? std::to_string(*sum) : std::string("more than 9.2e18")) + "+ states (" + label(k) +
                  " spans " + std::to_string(s.nodes.size()) + " frames x " + std::to_string(s.cap) +
                  " durations): use shorter bounds, labels or a lower frame rate");
    total_states = *sum;
  }

  // Cut edges: from node (c, i) to node (d, j + 1).
  std::vector<std::vector<std::pair<int64_t, double>>> cut_from(n);
  for (const ClipCut& c : cuts) {
    if (c.from_clip < 0 || static_cast<size_t>(c.from_clip) >= num_clips || c.to_clip < 0 ||
        static_cast<size_t>(c.to_clip) >= num_clips || c.from_frame < 0 || c.to_frame < 0 ||
        c.from_frame >= set.clips[c.from_clip].frames ||
        c.to_frame >= set.clips[c.to_clip].frames)
      throw Error("compose: a cut names a frame outside its clip");
    if (c.to_frame + 1 >= set.clips[c.to_clip].frames) continue;
    cut_from[first_node[c.from_clip] + c.from_frame].emplace_back(first_node[c.to_clip] + c.to_frame + 1, c.cost);
  }

  struct Key {
    double cost;
    int64_t cuts, frames, state;
    bool operator>(const Key& o) const {
      return std::tie(cost, cuts, frames, state) > std::tie(o.cost, o.cuts, o.frames, o.state);
    }
  };
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> cost(total_states, inf);
  std::vector<int64_t> ncuts(total_states, 0), frames(total_states, 0), pred(total_states, -1);
  std::vector<uint8_t> done(total_states, 0);
  std::priority_queue<Key, std::vector<Key>, std::greater<Key>> queue;
  auto state_of = [&](size_t k, int64_t v, int64_t c) { return steps[k].base + steps[k].local[v] * steps[k].cap + (c - 1); };
  std::vector<double> edge_cost(total_states, 0.0);  // cost of the edge from pred
  auto relax = [&](int64_t from, int64_t to, double add, int64_t add_cuts) {
    const double c = (from < 0 ? 0.0 : cost[from]) + add;
    const int64_t nc = (from < 0 ? 0 : ncuts[from]) + add_cuts, nf = (from < 0 ? 0 : frames[from]) + 1;
    if (done[to] || !(std::tie(c, nc, nf) < std::tie(cost[to], ncuts[to], frames[to]))) return;
    cost[to] = c;
    ncuts[to] = nc;
    frames[to] = nf;
    pred[to] = from;
    edge_cost[to] = add;
    queue.push({c, nc, nf, to});
  };
  for (int64_t v : steps[0].range_starts) relax(-1, state_of(0, v, 1), 0.0, 0);

  std::vector<uint8_t> reached(K, 0), satisfied(K, 0);
  std::vector<int64_t> longest(K, 0);
  int64_t goal = -1;
  while (!queue.empty()) {
    const Key top = queue.top();
    queue.pop();
    const int64_t s = top.state;
    if (done[s]) continue;
    done[s] = 1;
    size_t k = K - 1;
    while (steps[k].base > s) --k;
    const StepFrames& st = steps[k];
    const int64_t local = (s - st.base) / st.cap, c = (s - st.base) % st.cap + 1, v = st.nodes[local];
    reached[k] = 1;
    longest[k] = std::max(longest[k], c);
    if (c >= st.min_frames) satisfied[k] = 1;
    if (k == K - 1 && c >= st.min_frames && st.range_end[local]) {
      goal = s;
      break;
    }
    auto visit = [&](int64_t t, double add, int64_t is_cut) {
      if (st.local[t] >= 0) {
        int64_t nc = c + 1;
        if (st.max_frames > 0 && nc > st.max_frames) nc = -1;
        else nc = std::min(nc, st.cap);
        if (nc > 0) relax(s, state_of(k, t, nc), add, is_cut);
      }
      if (k + 1 < K && c >= st.min_frames && steps[k + 1].local[t] >= 0) relax(s, state_of(k + 1, t, 1), add, is_cut);
    };
    if (v + 1 < n && clip_of(v + 1) == clip_of(v)) visit(v + 1, 0.0, 0);
    for (const auto& [t, add] : cut_from[v]) visit(t, add, 1);
  }

  if (goal < 0) {
    size_t last = 0;
    for (size_t k = 0; k < K; ++k)
      if (reached[k]) last = k;
    const std::string min_text = script[last].min.set() ? Describe(script[last].min) : "1 frame";
    if (!satisfied[last]) {
      char buf[200];
      std::snprintf(buf, sizeof(buf), ": cannot play its frames for %s (%lld frames at %g fps); the longest run "
                    "reached is %lld frames: too few frames or no loop among them",
                    min_text.c_str(), static_cast<long long>(steps[last].min_frames), fps,
                    static_cast<long long>(longest[last]));
      throw Error("script: " + label(last) + buf);
    }
    if (last + 1 < K)
      throw Error("script: " + label(last + 1) + ": cannot be entered from " + label(last) +
                  ": no continuation or cut leads from its frames into this step's frames" +
                  (script[last].max.set() ? " within " + label(last) + "'s upper bound" : ""));
    throw Error("script: " + label(K - 1) + ": cannot reach the last frame of its range" +
                (script[K - 1].max.set() ? " within its upper bound " + Describe(script[K - 1].max) : ""));
  }

  // Back to front: the states of the path.
  std::vector<int64_t> path;
  for (int64_t s = goal; s >= 0; s = pred[s]) path.push_back(s);
  std::reverse(path.begin(), path.end());
  Playlist p;
  p.fps = fps;
  p.blend_margin_frames = options.blend_margin_frames;
  p.script = script_text;
  for (const Clip& c : set.clips) p.clips.push_back({c.name, c.frames});
  int64_t prev_node = -1;
  size_t prev_step = 0;
  for (size_t q = 0; q < path.size(); ++q) {
    const int64_t s = path[q];
    size_t k = K - 1;
    while (steps[k].base > s) --k;
    const int64_t v = steps[k].nodes[(s - steps[k].base) / steps[k].cap];
    const int clip = clip_of(v);
    const int64_t f = v - first_node[clip];
    const bool natural = prev_node >= 0 && v == prev_node + 1 && clip_of(prev_node) == clip;
    if (q > 0 && natural && k == prev_step) {
      p.entries.back().last = f;
    } else {
      PlaylistEntry e;
      e.step = script[k].name;
      e.clip = set.clips[clip].name;
      e.first = e.last = f;
      if (q == 0) {
        e.transition = "start";
      } else if (natural) {
        e.transition = "continue";
      } else {
        e.transition = "cut";
        e.cut_from = prev_node - first_node[clip_of(prev_node)];
        e.cut_to = f - 1;
        e.cut_cost = edge_cost[s];
        PlaylistEntry& before = p.entries.back();
        const int64_t before_frames = set.clips[set.Find(before.clip)].frames;
        before.blend_out = std::min(options.blend_margin_frames, before_frames - 1 - before.last);
        e.blend_in = std::min(options.blend_margin_frames, e.first);
      }
      p.entries.push_back(e);
    }
    prev_node = v;
    prev_step = k;
  }
  return p;
}

}  // namespace sbmpd
