// Reset and exception vectors for the Cortex-M4F image (QEMU mps2-an386).
// Reset: enable the FPU (CPACR) before any floating-point instruction, copy .data from its
// load address, zero .bss, run static constructors, call main(), exit with its status via
// semihosting. Symbols come from mps2_an386.ld. No crt0, no newlib start-up, no heap.
#include <cstdint>

#include "semihosting.hpp"

extern "C" {
extern std::uint32_t __stack_top__[];
extern std::uint32_t __data_load__[];
extern std::uint32_t __data_start__[];
extern std::uint32_t __data_end__[];
extern std::uint32_t __bss_start__[];
extern std::uint32_t __bss_end__[];
using InitFn = void (*)();
extern InitFn __preinit_array_start[];
extern InitFn __preinit_array_end[];
extern InitFn __init_array_start[];
extern InitFn __init_array_end[];

// The application's main(), reached through its assembler name: ISO C++ forbids calling
// ::main from the program itself.
int flexarm_app_main() __asm__("main");
[[noreturn]] void Reset_Handler();
void flexarm_reset_continue();
void NMI_Handler();
void HardFault_Handler();
void MemManage_Handler();
void BusFault_Handler();
void UsageFault_Handler();
void Default_Handler();
// Weak: an image that runs on the SysTick interrupt defines its own (target_main.cpp).
void SysTick_Handler() __attribute__((weak, alias("Default_Handler")));
void PendSV_Handler() __attribute__((weak, alias("Default_Handler")));
[[noreturn]] void __assert_func(const char* file, int line, const char* func, const char* expr);
}

namespace {
using Handler = void (*)();

// Exit statuses of the image besides main()'s own (documented in docs/cross.md).
constexpr std::uint32_t kExitFault = 100;   // a fault exception was taken
constexpr std::uint32_t kExitAssert = 101;  // __assert_func
constexpr std::uint32_t kExitIrq = 102;     // an unexpected interrupt

[[noreturn]] void die(const char* what, std::uint32_t status) {
  flexarm::board::Line().str("flexarm m4f: ").str(what).flush();
  flexarm::board::sh_exit(status);
}

struct VectorTable {
  std::uint32_t* initial_sp;
  Handler vectors[15 + 32];  // 15 system exceptions + the first 32 external IRQs of AN386
};
}  // namespace

// Placed at 0x0 by the linker script (KEEP survives --gc-sections).
__attribute__((section(".isr_vector"), used)) const VectorTable g_vector_table = {
    __stack_top__,
    {
        Reset_Handler,   NMI_Handler,     HardFault_Handler, MemManage_Handler, BusFault_Handler, UsageFault_Handler,
        nullptr,         nullptr,         nullptr,           nullptr,  // reserved
        Default_Handler,                                               // SVCall
        Default_Handler,                                               // DebugMonitor
        nullptr,                                                       // reserved
        PendSV_Handler,                                                // PendSV (weak: Default_Handler unless defined)
        SysTick_Handler,                                               // SysTick (weak: Default_Handler unless defined)
        Default_Handler, Default_Handler, Default_Handler,   Default_Handler,   Default_Handler,  Default_Handler,
        Default_Handler, Default_Handler, Default_Handler,   Default_Handler,   Default_Handler,  Default_Handler,
        Default_Handler, Default_Handler, Default_Handler,   Default_Handler,   Default_Handler,  Default_Handler,
        Default_Handler, Default_Handler, Default_Handler,   Default_Handler,   Default_Handler,  Default_Handler,
        Default_Handler, Default_Handler, Default_Handler,   Default_Handler,   Default_Handler,  Default_Handler,
        Default_Handler, Default_Handler,
    }};

// Naked: no compiler-generated prologue, so not a single instruction (in particular no
// VFP register spill) runs before CPACR grants CP10/CP11 full access.
extern "C" __attribute__((naked, noreturn)) void Reset_Handler() {
  asm volatile(
      "ldr r0, =__stack_top__\n\t"
      "mov sp, r0\n\t"
      "ldr r0, =0xE000ED88\n\t"  // SCB->CPACR
      "ldr r1, [r0]\n\t"
      "orr r1, r1, #(0xF << 20)\n\t"  // CP10, CP11: full access
      "str r1, [r0]\n\t"
      "dsb\n\t"
      "isb\n\t"
      "b flexarm_reset_continue\n\t"
      ".ltorg");
}

extern "C" void flexarm_reset_continue() {
  const std::uint32_t* src = __data_load__;
  for (std::uint32_t* dst = __data_start__; dst < __data_end__;) *dst++ = *src++;
  for (std::uint32_t* dst = __bss_start__; dst < __bss_end__;) *dst++ = 0U;
  for (InitFn* f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (InitFn* f = __init_array_start; f < __init_array_end; ++f) (*f)();
  const int status = flexarm_app_main();
  flexarm::board::sh_exit(static_cast<std::uint32_t>(status));
}

extern "C" void NMI_Handler() { die("NMI", kExitFault); }
extern "C" void HardFault_Handler() { die("HardFault", kExitFault); }
extern "C" void MemManage_Handler() { die("MemManage fault", kExitFault); }
extern "C" void BusFault_Handler() { die("BusFault", kExitFault); }
extern "C" void UsageFault_Handler() { die("UsageFault", kExitFault); }
extern "C" void Default_Handler() { die("unexpected exception", kExitIrq); }

// Our own: newlib's __assert_func pulls in fprintf, stdio and malloc.
extern "C" void __assert_func(const char* file, int line, const char* func, const char* expr) {
  flexarm::board::Line()
      .str("flexarm m4f: assertion failed: ")
      .str(expr != nullptr ? expr : "?")
      .str(" (")
      .str(file != nullptr ? file : "?")
      .str(":")
      .i32(line)
      .str(" ")
      .str(func != nullptr ? func : "?")
      .str(")")
      .flush();
  flexarm::board::sh_exit(kExitAssert);
}
