// DelayedQueue: points whose neighbourhood was not yet valid wait here and are re-evaluated at
// every later frame (the paper's time-delayed S-T normal estimation), at most `max_retries`
// times, then discarded. Each entry is one query point standing for the dense points it
// represents ("members"); a decision releases every member with that fate.
//
// Entries and members live in two flat arrays in arrival order; each frame compacts the
// survivors in place. Capacities are fixed by the settings and reserved up front, so the queue
// never allocates after construction; when full, the oldest entries are discarded first. The
// arrays are reserved half again as large as the capacities: entries discarded to make room
// leave a dead prefix, and the slack lets it be dropped once per half-capacity of arrivals
// instead of once per arrival (which made a full queue quadratic on dense scans).
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/dynamic/labels.hpp>

namespace dlivo::dynamic {

struct DelayedQueueSettings {
  int max_retries = 6;               ///< re-evaluations after the first one [count]
  std::size_t max_entries = 40000;   ///< queued query points [count]
  std::size_t max_members = 400000;  ///< dense points they stand for [count]
};

/// One dense point represented by a queued query.
struct PendingMember {
  std::uint32_t index = 0;                      ///< index in its scan
  Eigen::Vector3f p = Eigen::Vector3f::Zero();  ///< world position [m]
  double t = 0.0;                               ///< absolute time [s]
};

/// One queued query point.
struct PendingEntry {
  std::uint64_t scan_id = 0;
  Eigen::Vector3f q = Eigen::Vector3f::Zero();       ///< query position, world [m]
  double t = 0.0;                                    ///< query time [s]
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();  ///< sensor origin of its scan [m]
  int retries = 0;                                   ///< re-evaluations so far
  std::size_t member_begin = 0;                      ///< into the member array
  std::size_t member_count = 0;
  /// Bookkeeping of the evaluator: the neighbours its last reading found when it came back
  /// short (-1: it did not, or the entry moved since), and the end time of the newest scan
  /// then [s]. The map has changed since only by the scans ending at or after that time.
  int short_found = -1;
  double short_since = 0.0;
};

/// What a re-evaluation concluded.
enum class Decision : std::uint8_t { kRetry, kStatic, kDynamic };

class DelayedQueue {
 public:
  explicit DelayedQueue(const DelayedQueueSettings& settings = {}) { configure(settings); }

  void configure(const DelayedQueueSettings& settings) {
    DLIVO_ENSURE(settings.max_retries >= 0, "DelayedQueue: max_retries must be >= 0");
    DLIVO_ENSURE(settings.max_entries > 0 && settings.max_members > 0,
                 "DelayedQueue: capacities must be positive");
    settings_ = settings;
    entries_.clear();
    members_.clear();
    entries_.reserve(slack(settings.max_entries));
    members_.reserve(slack(settings.max_members));
    head_ = 0;
    member_head_ = 0;
  }
  const DelayedQueueSettings& settings() const { return settings_; }

  std::size_t size() const { return entries_.size() - head_; }
  std::size_t num_members() const { return members_.size() - member_head_; }
  bool empty() const { return size() == 0; }

  /// Queue a query with its members. If the queue is full, the oldest entries are discarded
  /// (appended to `released`) to make room; with max_retries == 0 the members are discarded
  /// at once. Returns false if the entry could not be queued at all (more members than the
  /// whole queue holds): its members are then discarded too.
  bool push(const PendingEntry& entry, const PendingMember* members, std::size_t n,
            std::vector<ReleasedPoint>& released) {
    if (settings_.max_retries == 0 || n > settings_.max_members) {
      for (std::size_t i = 0; i < n; ++i)
        release(entry.scan_id, members[i], Fate::kDiscarded, released);
      return false;
    }
    // Make room: discard the oldest entries until the live content fits, then drop the
    // discarded prefix if the arrays have no room left at their ends.
    while (size() + 1 > settings_.max_entries || num_members() + n > settings_.max_members)
      discard_front(released);
    if (entries_.size() + 1 > slack(settings_.max_entries) ||
        members_.size() + n > slack(settings_.max_members))
      compact_front();
    PendingEntry e = entry;
    e.retries = 0;
    e.member_begin = members_.size();
    e.member_count = n;
    for (std::size_t i = 0; i < n; ++i) members_.push_back(members[i]);
    entries_.push_back(e);
    return true;
  }

  /// Whether the next re-evaluation of e is its last: undecided then, it is discarded.
  bool last_try(const PendingEntry& e) const { return e.retries + 1 >= settings_.max_retries; }

  /// Re-evaluate every queued entry with `evaluate(PendingEntry&) -> Decision` (which may
  /// update the entry's short_found and short_since, nothing else). Decided entries release
  /// their members with that fate; an undecided entry that has used its last retry is
  /// discarded. Survivors stay in arrival order.
  template <typename Evaluate>
  void process(Evaluate&& evaluate, std::vector<ReleasedPoint>& released) {
    std::size_t out = 0, member_out = 0;
    for (std::size_t i = head_; i < entries_.size(); ++i) {
      PendingEntry e = entries_[i];
      const Decision d = evaluate(e);
      ++e.retries;
      Fate fate = Fate::kDiscarded;
      bool keep = false;
      if (d == Decision::kStatic) {
        fate = Fate::kStatic;
      } else if (d == Decision::kDynamic) {
        fate = Fate::kDynamic;
      } else {
        keep = e.retries < settings_.max_retries;
      }
      if (!keep) {
        for (std::size_t m = 0; m < e.member_count; ++m)
          release(e.scan_id, members_[e.member_begin + m], fate, released);
        continue;
      }
      // Move the survivor and its members down (never overlapping forward: out <= i).
      for (std::size_t m = 0; m < e.member_count; ++m)
        members_[member_out + m] = members_[e.member_begin + m];
      e.member_begin = member_out;
      member_out += e.member_count;
      entries_[out++] = e;
    }
    entries_.resize(out);
    members_.resize(member_out);
    head_ = 0;
    member_head_ = 0;
  }

  /// Apply a rigid correction to the entries of scan `scan_id` (delta = T_new * T_old^-1).
  void correct_scan(std::uint64_t scan_id, const Eigen::Isometry3d& delta) {
    const Eigen::Matrix3f R = delta.linear().cast<float>();
    const Eigen::Vector3f t = delta.translation().cast<float>();
    // The scan's entries are the newest: walk back from the end.
    for (std::size_t i = entries_.size(); i-- > head_;) {
      PendingEntry& e = entries_[i];
      if (e.scan_id != scan_id) break;
      e.q = R * e.q + t;
      e.origin = R * e.origin + t;
      e.short_found = -1;  // read where it no longer is
      for (std::size_t m = 0; m < e.member_count; ++m) {
        PendingMember& pm = members_[e.member_begin + m];
        pm.p = R * pm.p + t;
      }
    }
  }

  /// Visit the queued entries (oldest first) and their members.
  template <typename F>
  void for_each(F&& f) const {
    for (std::size_t i = head_; i < entries_.size(); ++i)
      f(entries_[i], members_.data() + entries_[i].member_begin);
  }

  /// Discard everything still queued (end of a run), appending the members to `released`.
  void flush(std::vector<ReleasedPoint>& released) {
    while (!empty()) discard_front(released);
    entries_.clear();
    members_.clear();
    head_ = member_head_ = 0;
  }

 private:
  /// Physical room of an array holding at most `capacity` live items.
  static std::size_t slack(std::size_t capacity) { return capacity + capacity / 2 + 1; }

  static void release(std::uint64_t scan_id, const PendingMember& m, Fate fate,
                      std::vector<ReleasedPoint>& out) {
    out.push_back({scan_id, m.index, fate, m.p, m.t});
  }

  void discard_front(std::vector<ReleasedPoint>& released) {
    const PendingEntry& e = entries_[head_];
    for (std::size_t m = 0; m < e.member_count; ++m)
      release(e.scan_id, members_[e.member_begin + m], Fate::kDiscarded, released);
    member_head_ = e.member_begin + e.member_count;
    ++head_;
  }

  /// Drop the discarded prefix so that the arrays have room at their ends again.
  void compact_front() {
    std::size_t out = 0;
    for (std::size_t i = head_; i < entries_.size(); ++i) {
      PendingEntry e = entries_[i];
      e.member_begin -= member_head_;
      entries_[out++] = e;
    }
    entries_.resize(out);
    for (std::size_t m = member_head_; m < members_.size(); ++m)
      members_[m - member_head_] = members_[m];
    members_.resize(members_.size() - member_head_);
    head_ = 0;
    member_head_ = 0;
  }

  DelayedQueueSettings settings_;
  std::vector<PendingEntry> entries_;
  std::vector<PendingMember> members_;
  std::size_t head_ = 0;         ///< entries before it were discarded to make room
  std::size_t member_head_ = 0;  ///< members before it belong to discarded entries
};

}  // namespace dlivo::dynamic
