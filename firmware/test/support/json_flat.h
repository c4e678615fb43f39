// Test-side JSON reader, independent of the firmware's jsmn wrapper: parses one JSON text
// strictly (RFC 8259) into a flat map "path -> scalar", e.g. segs[0].beta[1] -> 60.5, so that
// replies can be checked for validity and compared field by field. Test code only (std::map).
#pragma once

#include <ctype.h>
#include <stdlib.h>

#include <map>
#include <string>

namespace testjson {

struct Scalar {
    enum Kind { number, string, boolean, null, empty_object, empty_array } kind;
    std::string text;  // numbers: the literal; strings: the decoded-as-raw content
    double num = 0;
};

using Flat = std::map<std::string, Scalar>;

class Reader {
public:
    explicit Reader(const std::string& s, bool allow_dup = false) : s_(s), allow_dup_(allow_dup) {}

    // A duplicated key was seen (and, with allow_dup, tolerated).
    bool saw_dup() const { return saw_dup_; }

    // True when s is exactly one JSON value (whitespace around allowed).
    bool parse(Flat* out, bool want_object = true) {
        out_ = out;
        ws();
        if (want_object && (i_ >= s_.size() || s_[i_] != '{')) return false;
        if (!value("", 0)) return false;
        ws();
        return i_ == s_.size();
    }

private:
    void ws() {
        while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r')) ++i_;
    }
    bool lit(const char* w) {
        size_t n = 0;
        while (w[n]) ++n;
        if (s_.compare(i_, n, w) != 0) return false;
        i_ += n;
        return true;
    }
    bool string(std::string* out) {
        if (i_ >= s_.size() || s_[i_] != '"') return false;
        ++i_;
        out->clear();
        while (i_ < s_.size()) {
            const unsigned char c = static_cast<unsigned char>(s_[i_]);
            if (c == '"') {
                ++i_;
                return true;
            }
            if (c < 0x20) return false;
            if (c == '\\') {
                if (++i_ >= s_.size()) return false;
                const char e = s_[i_];
                if (e == 'u') {
                    for (int k = 1; k <= 4; ++k)
                        if (i_ + k >= s_.size() || !isxdigit(static_cast<unsigned char>(s_[i_ + k]))) return false;
                    out->append(s_, i_ - 1, 6);
                    i_ += 5;
                    continue;
                }
                if (!strchr_("\"\\/bfnrt", e)) return false;
                out->push_back('\\');
                out->push_back(e);
                ++i_;
                continue;
            }
            out->push_back(static_cast<char>(c));
            ++i_;
        }
        return false;
    }
    static bool strchr_(const char* set, char c) {
        for (; *set; ++set)
            if (*set == c) return true;
        return false;
    }
    bool number(std::string* out) {
        const size_t b = i_;
        if (i_ < s_.size() && s_[i_] == '-') ++i_;
        if (i_ >= s_.size()) return false;
        if (s_[i_] == '0') {
            ++i_;
        } else if (isdigit(static_cast<unsigned char>(s_[i_]))) {
            while (i_ < s_.size() && isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
        } else {
            return false;
        }
        if (i_ < s_.size() && s_[i_] == '.') {
            ++i_;
            if (i_ >= s_.size() || !isdigit(static_cast<unsigned char>(s_[i_]))) return false;
            while (i_ < s_.size() && isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
        }
        if (i_ < s_.size() && (s_[i_] == 'e' || s_[i_] == 'E')) {
            ++i_;
            if (i_ < s_.size() && (s_[i_] == '+' || s_[i_] == '-')) ++i_;
            if (i_ >= s_.size() || !isdigit(static_cast<unsigned char>(s_[i_]))) return false;
            while (i_ < s_.size() && isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
        }
        *out = s_.substr(b, i_ - b);
        return true;
    }
    bool value(const std::string& path, int depth) {
        if (depth > 16) return false;
        ws();
        if (i_ >= s_.size()) return false;
        const char c = s_[i_];
        Scalar sc{Scalar::null, ""};
        if (c == '{') {
            ++i_;
            ws();
            if (i_ < s_.size() && s_[i_] == '}') {
                ++i_;
                (*out_)[path] = Scalar{Scalar::empty_object, ""};
                return true;
            }
            for (;;) {
                ws();
                std::string k;
                if (!string(&k)) return false;
                const std::string p = path.empty() ? k : path + "." + k;
                if (out_->count(p) || dup_prefix(p)) {  // duplicate key
                    saw_dup_ = true;
                    if (!allow_dup_) return false;
                }
                ws();
                if (i_ >= s_.size() || s_[i_] != ':') return false;
                ++i_;
                if (!value(p, depth + 1)) return false;
                ws();
                if (i_ < s_.size() && s_[i_] == ',') {
                    ++i_;
                    continue;
                }
                if (i_ < s_.size() && s_[i_] == '}') {
                    ++i_;
                    return true;
                }
                return false;
            }
        }
        if (c == '[') {
            ++i_;
            ws();
            if (i_ < s_.size() && s_[i_] == ']') {
                ++i_;
                (*out_)[path] = Scalar{Scalar::empty_array, ""};
                return true;
            }
            for (int n = 0;; ++n) {
                if (!value(path + "[" + std::to_string(n) + "]", depth + 1)) return false;
                ws();
                if (i_ < s_.size() && s_[i_] == ',') {
                    ++i_;
                    continue;
                }
                if (i_ < s_.size() && s_[i_] == ']') {
                    ++i_;
                    return true;
                }
                return false;
            }
        }
        if (c == '"') {
            sc.kind = Scalar::string;
            if (!string(&sc.text)) return false;
        } else if (lit("true")) {
            sc = Scalar{Scalar::boolean, "true"};
        } else if (lit("false")) {
            sc = Scalar{Scalar::boolean, "false"};
        } else if (lit("null")) {
            sc = Scalar{Scalar::null, "null"};
        } else {
            sc.kind = Scalar::number;
            if (!number(&sc.text)) return false;
            sc.num = strtod(sc.text.c_str(), nullptr);
        }
        (*out_)[path] = sc;
        return true;
    }
    // One probe string reused: the fuzz targets run this for every key of every line.
    bool dup_prefix(const std::string& p) const {
        for (const char sep : {'.', '['}) {
            probe_.assign(p);
            probe_.push_back(sep);
            auto it = out_->lower_bound(probe_);
            if (it != out_->end() && it->first.compare(0, probe_.size(), probe_) == 0) return true;
        }
        return false;
    }

    mutable std::string probe_;
    const std::string& s_;
    bool allow_dup_;
    bool saw_dup_ = false;
    size_t i_ = 0;
    Flat* out_ = nullptr;
};

inline bool parse(const std::string& s, Flat* out) { return Reader(s).parse(out); }

// True when key k (a top-level or nested path) or anything below it is present.
inline bool has(const Flat& f, const std::string& k) {
    if (f.count(k)) return true;
    auto it = f.lower_bound(k + ".");
    if (it != f.end() && it->first.compare(0, k.size() + 1, k + ".") == 0) return true;
    it = f.lower_bound(k + "[");
    return it != f.end() && it->first.compare(0, k.size() + 1, k + "[") == 0;
}

// Compares want (expected) with got: same scalars, numbers within tol. subset: only the paths
// of want are looked at; otherwise the path sets must be equal. skip(path) paths are not compared.
template <typename Skip>
bool match(const Flat& want, const Flat& got, double tol, bool subset, Skip skip, std::string* why) {
    for (const auto& kv : want) {
        if (skip(kv.first)) continue;
        auto it = got.find(kv.first);
        if (it == got.end()) {
            *why = "missing " + kv.first;
            return false;
        }
        const Scalar &a = kv.second, &b = it->second;
        if (a.kind != b.kind) {
            *why = "type of " + kv.first;
            return false;
        }
        if (a.kind == Scalar::number) {
            const double d = a.num - b.num;
            if (!(d <= tol && d >= -tol)) {
                *why = kv.first + ": want " + a.text + ", got " + b.text;
                return false;
            }
        } else if (a.text != b.text) {
            *why = kv.first + ": want " + a.text + ", got " + b.text;
            return false;
        }
    }
    if (!subset) {
        for (const auto& kv : got) {
            if (!want.count(kv.first) && !skip(kv.first)) {
                *why = "unexpected " + kv.first;
                return false;
            }
        }
    }
    return true;
}

}  // namespace testjson
