// The one fixed-capacity ring buffer of the code: the estimators' and the controller's short
// histories. Memory is taken at construction only: pushing, reading and clearing allocate
// nothing (the hot paths rely on it).
#ifndef CDPR_PRINTER_CORE_RING_BUFFER_H
#define CDPR_PRINTER_CORE_RING_BUFFER_H

#include <cstddef>
#include <stdexcept>
#include <vector>

namespace cdpr_printer
{
namespace core
{
/// The last `capacity` values pushed, oldest first: `buffer[0]` is the oldest, `newest(0)` the
/// newest. Pushing onto a full buffer drops the oldest.
template <typename T>
class RingBuffer
{
public:
  /// `capacity` >= 1 (std::invalid_argument otherwise).
  explicit RingBuffer(std::size_t capacity) : slots_(checked(capacity)) {}

  std::size_t capacity() const { return slots_.size(); }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == slots_.size(); }

  /// Appends `value`, dropping the oldest when full.
  void push(const T& value) { pushSlot() = value; }
  /// Appends a slot and returns it for the caller to fill in place (it holds whatever the
  /// reused slot held: every field must be written).
  T& pushSlot()
  {
    T& slot = slots_[(head_ + size_) % slots_.size()];
    if (size_ < slots_.size())
    {
      ++size_;
    }
    else
    {
      head_ = (head_ + 1) % slots_.size();
    }
    return slot;
  }
  /// Drops the oldest value (nothing when empty).
  void popOldest()
  {
    if (size_ > 0)
    {
      head_ = (head_ + 1) % slots_.size();
      --size_;
    }
  }
  void clear() { head_ = size_ = 0; }

  /// The k-th oldest value (k < size()).
  T& operator[](std::size_t k) { return slots_[(head_ + k) % slots_.size()]; }
  const T& operator[](std::size_t k) const { return slots_[(head_ + k) % slots_.size()]; }
  /// The k-th newest value (k < size(); 0: the newest).
  T& newest(std::size_t k = 0) { return (*this)[size_ - 1 - k]; }
  const T& newest(std::size_t k = 0) const { return (*this)[size_ - 1 - k]; }

private:
  static std::size_t checked(std::size_t capacity)
  {
    if (capacity == 0)
    {
      throw std::invalid_argument("RingBuffer: capacity 0");
    }
    return capacity;
  }

  std::vector<T> slots_;
  std::size_t head_ = 0;  // the oldest value's slot
  std::size_t size_ = 0;
};

}  // namespace core
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CORE_RING_BUFFER_H
