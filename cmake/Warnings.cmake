# SPDX-License-Identifier: BSD-3-Clause
# Warnings and sanitizers come from INTERFACE targets, linked as $<BUILD_INTERFACE:...>, never global flags.
add_library(ignav_warnings INTERFACE)
target_compile_options(ignav_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow=local -Wnon-virtual-dtor)
if(IGNAV_WERROR)
  target_compile_options(ignav_warnings INTERFACE -Werror)
endif()
if(IGNAV_SANITIZE)
  target_compile_options(ignav_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(ignav_warnings INTERFACE -fsanitize=address,undefined)
endif()
