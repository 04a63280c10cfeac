#pragma once
/// @file text.hpp
/// Text escaping shared by the writers of XML-based outputs: the MJCF export, the SVG figures
/// and animations, the HTML report.

#include <string>

namespace tcpfinger {

/// `s` as XML character data or an attribute value (either quote): & < > " ' written as
/// &amp; &lt; &gt; &quot; &#39;, every other byte as it is.
std::string XmlEscape(const std::string& s);

}  // namespace tcpfinger
