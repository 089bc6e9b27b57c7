// Counts heap allocations in a test binary: replaces the global operator new / delete (so
// include it in exactly one file of a test) and counts while `g_counting` is set.
#ifndef CDPR_PRINTER_TEST_UNIT_ALLOCATION_COUNTER_H
#define CDPR_PRINTER_TEST_UNIT_ALLOCATION_COUNTER_H

#include <atomic>
#include <cstdlib>
#include <new>

namespace cdpr_printer
{
namespace test
{
inline std::atomic<long> g_allocations{0};
inline std::atomic<bool> g_counting{false};
}  // namespace test
}  // namespace cdpr_printer

void* operator new(std::size_t size)
{
  if (cdpr_printer::test::g_counting)
  {
    ++cdpr_printer::test::g_allocations;
  }
  if (void* p = std::malloc(size == 0 ? 1 : size))
  {
    return p;
  }
  throw std::bad_alloc();
}

void operator delete(void* p) noexcept { std::free(p); }

void operator delete(void* p, std::size_t) noexcept { std::free(p); }

#endif  // CDPR_PRINTER_TEST_UNIT_ALLOCATION_COUNTER_H
