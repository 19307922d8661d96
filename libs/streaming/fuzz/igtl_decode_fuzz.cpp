// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target for the OpenIGTLink decoder: any bytes, as a whole message and as a header plus
// a body, then through every content decoder. It must never crash, overread or hang; errors are
// fine. Built by `make fuzz` (clang's libFuzzer, with AddressSanitizer and UBSan).
#include <cstddef>
#include <cstdint>

#include "ignav/streaming/igtl.hpp"

namespace igtl = ignav::streaming::igtl;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const igtl::ByteView bytes(data, size);
  igtl::DecodeLimits limits;
  limits.max_body_bytes = 1 << 20;
  // As a framed message.
  if (auto m = igtl::decode_message(bytes, limits)) {
    (void)igtl::encode_message(*m);
  }
  // As a header, then whatever follows as its body with the header's CRC ignored.
  if (auto h = igtl::decode_header(bytes)) {
    const igtl::ByteView body = bytes.subspan(igtl::kHeaderSize);
    igtl::Header trusting = *h;
    trusting.body_size = body.size();
    trusting.crc = igtl::crc64(body);
    if (auto m = igtl::decode_body(trusting, body, limits)) {
      (void)igtl::encode_message(*m);
    }
  }
  // Every content decoder on the raw bytes.
  (void)igtl::decode_transform(bytes);
  (void)igtl::decode_position(bytes);
  (void)igtl::decode_tdata(bytes);
  (void)igtl::decode_point(bytes);
  (void)igtl::decode_status(bytes);
  (void)igtl::decode_string(bytes);
  (void)igtl::decode_command(bytes);
  if (auto im = igtl::decode_image(bytes)) (void)igtl::encode_image(*im);
  return 0;
}
