/* For wine 8 (Debian 12) only: Windows 10 and later have bcryptprimitives.dll, whose
 * ProcessPrng Rust's standard library (1.78 and later) draws its random numbers from;
 * wine 8 lacks the DLL. This stand-in, put beside the test host, answers with
 * RtlGenRandom (advapi32's SystemFunction036), which wine has. The FMUs' DLLs are not
 * changed: on Windows they load the system's own. */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length) {
  while (length > 0) {
    ULONG chunk = length > 0x10000000 ? 0x10000000 : (ULONG)length;
    if (!SystemFunction036(data, chunk)) return FALSE;
    data += chunk;
    length -= chunk;
  }
  return TRUE;
}
