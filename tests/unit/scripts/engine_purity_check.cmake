# The engine archive (LIB) must be a pure library (docs/architecture.md, "What each module
# promises"). Two checks:
#  1. no undefined reference to an I/O, environment, process or thread function, including the
#     _FORTIFY_SOURCE variants (__fprintf_chk, ...) and the standard streams stdin/stdout/stderr;
#  2. no writable data object: every object symbol lives in a read-only section (.rodata,
#     .data.rel.ro*), none in .data, .bss, thread-local or common storage.
# Expected outcome: passes on the engine; fails naming the symbol when either rule is broken.
execute_process(COMMAND nm -u ${LIB} OUTPUT_VARIABLE syms RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "nm failed on ${LIB}")
endif()
set(forbidden
    # stdio output and input, and their fortified and unlocked forms
    printf fprintf vprintf vfprintf dprintf vdprintf puts fputs putchar putc fputc fwrite fflush
    __printf_chk __fprintf_chk __vprintf_chk __vfprintf_chk __dprintf_chk __vdprintf_chk
    fputs_unlocked fwrite_unlocked putc_unlocked fputc_unlocked putchar_unlocked
    scanf fscanf vscanf vfscanf __isoc99_scanf __isoc99_fscanf __isoc99_vfscanf getchar getc fgetc
    fgets __fgets_chk fread __fread_chk gets
    stdin stdout stderr
    # files and descriptors
    fopen fopen64 fdopen freopen freopen64 fclose open open64 openat creat __open_2 __open64_2
    read __read_chk write pwrite writev close unlink remove rename mkdir mmap syslog
    # environment and process
    getenv secure_getenv setenv putenv exit _exit _Exit quick_exit atexit abort system popen
    perror fork execve execv execvp raise signal sigaction
    # threads
    pthread_create thrd_create)
set(bad "")
foreach(s ${forbidden})
  if(syms MATCHES "(^|\n) +U ${s}(@|\n)")
    list(APPEND bad ${s})
  endif()
endforeach()

execute_process(COMMAND objdump -t ${LIB} OUTPUT_VARIABLE table RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "objdump failed on ${LIB}")
endif()
string(REPLACE "\n" ";" lines "${table}")
set(writable "")
foreach(line ${lines})
  # objdump -t: VALUE FLAGS SECTION SIZE NAME; object symbols carry the flag O
  if(line MATCHES "^[0-9a-f]+ ......O ([^ \t]+)[ \t]+[0-9a-f]+ +(.+)$")
    set(sec "${CMAKE_MATCH_1}")
    set(name "${CMAKE_MATCH_2}")
    if(NOT sec MATCHES "^\\.rodata" AND NOT sec MATCHES "^\\.data\\.rel\\.ro")
      list(APPEND writable "${name} (${sec})")
    endif()
  elseif(line MATCHES "\\*COM\\*[ \t]+[0-9a-f]+ +(.+)$")
    list(APPEND writable "${CMAKE_MATCH_1} (common)")
  endif()
endforeach()
if(bad)
  message(SEND_ERROR "engine archive calls forbidden functions: ${bad}")
endif()
if(writable)
  message(SEND_ERROR "engine archive has writable data objects (mutable globals): ${writable}")
endif()
if(bad OR writable)
  message(FATAL_ERROR "engine purity check failed")
endif()
message(STATUS "engine archive is free of I/O, environment, exit and thread calls and of writable data")
