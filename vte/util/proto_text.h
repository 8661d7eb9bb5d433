// Typed configuration files: protobuf messages in text format. Unknown fields
// and syntax errors are refused with the file name, line and column.
#ifndef VTE_UTIL_PROTO_TEXT_H_
#define VTE_UTIL_PROTO_TEXT_H_

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "vte/util/file_util.h"

namespace vte {

namespace internal {
// Collects the first parse error with its position.
class TextFormatErrors : public google::protobuf::io::ErrorCollector {
 public:
  void AddError(int line, int column, const std::string& message) override {
    if (first_.empty())
      first_ = absl::StrCat(line + 1, ":", column + 1, ": ", message);
  }
  void AddWarning(int, int, const std::string&) override {}
  const std::string& first() const { return first_; }

 private:
  std::string first_;
};
}  // namespace internal

template <typename Message>
absl::StatusOr<Message> ParseTextProto(const std::string& text,
                                       const std::string& source_name) {
  Message message;
  internal::TextFormatErrors errors;
  google::protobuf::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  if (!parser.ParseFromString(text, &message)) {
    return absl::InvalidArgumentError(
        absl::StrCat(source_name, ":", errors.first()));
  }
  return message;
}

template <typename Message>
absl::StatusOr<Message> ReadTextProto(const std::string& path) {
  auto text = ReadFile(path);
  if (!text.ok()) return text.status();
  return ParseTextProto<Message>(*text, path);
}

template <typename Message>
absl::Status WriteTextProto(const std::string& path, const Message& message) {
  std::string text;
  if (!google::protobuf::TextFormat::PrintToString(message, &text)) {
    return absl::InternalError(absl::StrCat("cannot print ", path));
  }
  return WriteFileAtomically(path, text);
}

}  // namespace vte

#endif  // VTE_UTIL_PROTO_TEXT_H_
