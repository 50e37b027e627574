# flotsam_set_warnings(target): the project's warning set and per-target options.
function(flotsam_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(FLOTSAM_WARNINGS_AS_ERRORS)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  # Fused multiply-add changes rounding depending on what the compiler fuses;
  # keeping it off keeps results bit-identical across builds and thread counts.
  target_compile_options(${target} PRIVATE -ffp-contract=off)
  if(FLOTSAM_NATIVE)
    # The instruction set of the building machine (AVX2, AVX-512 where it
    # has them); with -ffp-contract=off above no multiply-add is fused, so
    # the results stay those of the portable build (bench/README.md).
    target_compile_options(${target} PRIVATE -march=native)
  endif()
  if(FLOTSAM_FUZZ)
    # Coverage for libFuzzer in every target, the fuzzers' main from
    # tests/fuzz; UBSan's findings are fatal so that the fuzzer sees them.
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link,address,undefined
                           -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  elseif(FLOTSAM_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()
