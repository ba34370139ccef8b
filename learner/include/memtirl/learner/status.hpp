/**
 * @file status.hpp
 * @brief Explicit error returns for the learner API (no exceptions cross it).
 */
#ifndef MEMTIRL_LEARNER_STATUS_HPP
#define MEMTIRL_LEARNER_STATUS_HPP

#include <optional>
#include <string>
#include <utility>

namespace memtirl::learner {

/** Why a call failed. */
enum class ErrorCode {
    kOk = 0,
    kInvalidArgument, ///< bad input: sizes, indices, NaN, inadmissible actions ...
    kIo,              ///< a file could not be read or written
    kNumerical,       ///< a solve failed (singular system, non-finite values)
    kCancelled,       ///< the progress callback asked to stop
    kInternal
};

/** Success, or an error code with a message that says what is wrong. */
class Status {
public:
    Status() = default;
    static Status ok() { return Status(); }
    static Status error(ErrorCode code, std::string message) { return Status(code, std::move(message)); }
    static Status invalid(std::string message) { return Status(ErrorCode::kInvalidArgument, std::move(message)); }

    bool is_ok() const { return code_ == ErrorCode::kOk; }
    explicit operator bool() const { return is_ok(); }
    ErrorCode code() const { return code_; }
    const std::string &message() const { return message_; }

private:
    Status(ErrorCode code, std::string message) : code_(code), message_(std::move(message)) {}
    ErrorCode code_ = ErrorCode::kOk;
    std::string message_;
};

/** A value or the Status that explains its absence. */
template <class T>
class Expected {
public:
    Expected(T value) : value_(std::move(value)) {}          // NOLINT: implicit by design
    Expected(Status status) : status_(std::move(status)) {}  // NOLINT: implicit by design
    bool has_value() const { return value_.has_value(); }
    explicit operator bool() const { return has_value(); }
    /** The value; call only when has_value(). On a temporary Expected the
     *  value is moved out, so `for (auto &x : *f())` does not dangle. */
    T &value() & { return *value_; }
    const T &value() const & { return *value_; }
    T value() && { return std::move(*value_); }
    T &operator*() & { return *value_; }
    const T &operator*() const & { return *value_; }
    T operator*() && { return std::move(*value_); }
    T *operator->() { return &*value_; }
    const T *operator->() const { return &*value_; }
    /** Status::ok() when a value is present. */
    const Status &status() const { return status_; }
    const std::string &error() const { return status_.message(); }

private:
    std::optional<T> value_;
    Status status_ = Status::ok();
};

} // namespace memtirl::learner
#endif
