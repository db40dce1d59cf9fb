#include "rwhe/cancel.h"

namespace rwhe {
namespace {

thread_local const std::atomic<bool>* current_flag = nullptr;

}  // namespace

const std::atomic<bool>* CancelFlag() { return current_flag; }

CancelScope::CancelScope(const std::atomic<bool>* flag) : previous_(current_flag) {
  current_flag = flag;
}

CancelScope::~CancelScope() { current_flag = previous_; }

}  // namespace rwhe
